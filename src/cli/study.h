// `isocast study`: the speed/accuracy trade measured over a grid of
// settings (study_cmd.cpp), the scaling and memory runs
// (study_scaling.cpp) and the charts both draw (study_charts.cpp).
#ifndef ISOCAST_CLI_STUDY_H
#define ISOCAST_CLI_STUDY_H

#include <isocast.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace iscli {

struct StudyOptions {
  bool quick = false;
  std::string out_dir = "out/study";
  std::vector<std::string> scenes;  // empty: the default list (full or quick)
  uint32_t width = 256, height = 256;
  bool have_size = false;
  int frames = 12;  // frames after frame 0 per setting
  bool have_frames = false;
  int threads = 2;
  bool accuracy = true, scaling = true;
  bool charts = true;
};

// The accuracy grid: writes OUT/study.csv and the Pareto charts.
void run_study_accuracy(const StudyOptions &o);
// Scaling with image size, volume size and threads, memory per structure,
// and the time from an isovalue change to the new image: OUT/scaling.csv,
// OUT/memory.csv, OUT/iso_change.csv and their charts.
void run_study_scaling(const StudyOptions &o);

// ---- charts (gnuplot, study_charts.cpp) ----
struct ChartSeries {
  std::string name;
  std::vector<std::pair<double, double>> points;  // drawn in this order
  bool lines = true;                              // joined, else points only
};
struct ChartPanel {
  std::string title, xlabel, ylabel;
  bool logx = false, logy = false;
  std::vector<ChartSeries> series;
};
struct Chart {
  std::string name;  // OUT/<name>.png, .gp and .dat
  std::string title;
  int columns = 1;  // panels per row
  std::vector<ChartPanel> panels;
};
// Writes OUT/<name>.dat and OUT/<name>.gp and runs gnuplot on the script
// when it is on PATH (draw = true). Returns the PNG's path, or "" with a
// note printed when gnuplot is missing or fails (the data stays).
std::string write_chart(const std::string &out_dir, const Chart &chart, bool draw);

// A number for the study's CSVs: %.6g, or inf, -inf, nan.
std::string csv_number(double v);

// mkdir -p; throws iscli::Error.
void make_directories(const std::string &path);

}  // namespace iscli

#endif
