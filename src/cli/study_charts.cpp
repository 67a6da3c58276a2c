// Charts for `isocast study`, drawn by gnuplot (Debian's gnuplot-nox, its
// pngcairo terminal): the study writes each chart's data and script next to
// the PNG, so a chart can be restyled or redrawn without re-measuring, and
// the CLI needs no plotting code of its own.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include "error.h"
#include "study.h"

extern char **environ;

namespace iscli {
namespace {

// gnuplot's string quoting: single quotes, a quote doubled.
std::string quoted(const std::string &s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "''";
    else out += c;
  }
  return out + "'";
}

// Runs `gnuplot script` in dir; false if it cannot start or fails.
bool run_gnuplot(const std::string &dir, const std::string &script, std::string &why) {
  std::string cmd_dir = dir;
  const char *argv[] = {"gnuplot", "-e", nullptr, script.c_str(), nullptr};
  std::string cd = "cd " + quoted(cmd_dir);
  argv[2] = cd.c_str();
  pid_t pid;
  int rc = posix_spawnp(&pid, "gnuplot", nullptr, nullptr, const_cast<char **>(argv), environ);
  if (rc != 0) {
    why = std::string("cannot run gnuplot: ") + std::strerror(rc) +
          " (install Debian's gnuplot-nox to draw the charts)";
    return false;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    why = "gnuplot failed on " + script;
    return false;
  }
  return true;
}

}  // namespace

void make_directories(const std::string &path) {
  // "" would put the outputs at "/": not a directory name.
  if (path.empty()) throw Error("empty output directory name");
  std::string part;
  for (size_t i = 0; i <= path.size(); ++i) {
    if (i == path.size() || path[i] == '/') {
      if (!part.empty() && mkdir(part.c_str(), 0777) != 0 && errno != EEXIST)
        throw Error("cannot create directory " + part + ": " + std::strerror(errno));
    }
    if (i < path.size()) part += path[i];
  }
  struct stat st;
  if (stat(path.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw Error("cannot write into " + path + ": not a directory");
}

std::string write_chart(const std::string &out_dir, const Chart &chart, bool draw) {
  const std::string dat = chart.name + ".dat", gp = chart.name + ".gp", png = chart.name + ".png";
  {
    // One gnuplot data block per panel and series, in order: index k.
    std::ofstream d(out_dir + "/" + dat);
    if (!d) throw Error("cannot write " + out_dir + "/" + dat);
    d.precision(9);
    for (const ChartPanel &p : chart.panels)
      for (const ChartSeries &s : p.series) {
        d << "# " << p.title << ": " << s.name << "\n";
        for (const auto &pt : s.points)
          if (std::isfinite(pt.first) && std::isfinite(pt.second))
            d << pt.first << " " << pt.second << "\n";
        d << "\n\n";
      }
  }
  const int cols = chart.columns < 1 ? 1 : chart.columns;
  const int rows = int((chart.panels.size() + size_t(cols) - 1) / size_t(cols));
  std::ofstream g(out_dir + "/" + gp);
  if (!g) throw Error("cannot write " + out_dir + "/" + gp);
  g << "# " << chart.title << " (written by isocast study; run: gnuplot " << gp << ")\n";
  g << "set terminal pngcairo size " << 480 * cols << "," << 380 * rows + 40
    << " font 'Sans,9' noenhanced\n";
  g << "set output " << quoted(png) << "\n";
  g << "set datafile missing 'nan'\nset grid\nset key top right font ',8'\n";
  g << "set multiplot layout " << rows << "," << cols << " title " << quoted(chart.title)
    << "\n";
  int index = 0;
  for (const ChartPanel &p : chart.panels) {
    g << "set title " << quoted(p.title) << "\n";
    g << "set xlabel " << quoted(p.xlabel) << "\nset ylabel " << quoted(p.ylabel) << "\n";
    g << (p.logx ? "set logscale x\n" : "unset logscale x\n");
    g << (p.logx ? "set format x '%g'\n" : "set format x\n");
    g << (p.logy ? "set logscale y\nset format y '%g'\n" : "unset logscale y\nset format y\n");
    g << "plot ";
    bool first = true;
    int style = 1;
    for (const ChartSeries &s : p.series) {
      if (!first) g << ", \\\n     ";
      first = false;
      g << quoted(dat) << " index " << index++ << " using 1:2 with "
        << (s.lines ? "linespoints" : "points") << " pt " << (style % 13 + 1) << " lc "
        << style << " title " << quoted(s.name);
      ++style;
    }
    if (first) g << "NaN notitle";
    g << "\n";
  }
  g << "unset multiplot\n";
  g.close();
  if (!draw) return "";
  std::string why;
  if (!run_gnuplot(out_dir, gp, why)) {
    std::printf("note: %s; the data and script are in %s/%s\n", why.c_str(), out_dir.c_str(),
                gp.c_str());
    return "";
  }
  return out_dir + "/" + png;
}

}  // namespace iscli
