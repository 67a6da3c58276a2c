/// \file test_spans.cpp
/// \brief The frame's row spans: every pixel whose ray meets the box lies in
/// its row's span, and every pixel of the inner span has a ray that meets it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <glm/glm.hpp>

#include "render/camera.h"
#include "render/spans.h"
#include "trace/ray.h"
#include "unit_util.h"

namespace isc {
namespace {

using test::mat;

// The ray of pixel (x, y) from the near to the far plane, as a frame sets
// it up (setupRay), clipped to the box [0, dims - 1].
bool pixelMeetsBox(const glm::dmat4& clipToIndex, int w, int h, int x, int y,
                   const int dims[3]) {
  const double nx = 2.0 * (x + 0.5) / w - 1.0, ny = 2.0 * (y + 0.5) / h - 1.0;
  const glm::dvec4 hn = clipToIndex * glm::dvec4(nx, ny, -1.0, 1.0);
  const glm::dvec4 hf = clipToIndex * glm::dvec4(nx, ny, 1.0, 1.0);
  const glm::dvec3 pn = glm::dvec3(hn) / hn.w, pf = glm::dvec3(hf) / hf.w;
  const glm::dvec3 d = pf - pn;
  const double len = std::sqrt(glm::dot(d, d));
  Ray r{{pn.x, pn.y, pn.z}, {d.x / len, d.y / len, d.z / len}, 0, 0, 0, 0};
  return clipToBox(r, dims, 0.0, len);
}

TEST(ScreenSpans, HoldEveryPixelThatMeetsTheBoxAndInnerOnlySuch) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  long meets = 0, inner = 0, innerCases = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int dims[3] = {2 + int(rng() % 60), 2 + int(rng() % 60), 1 + int(rng() % 60)};
    const int w = 8 + int(rng() % 90), h = 8 + int(rng() % 90);
    const glm::dvec3 c(0.5 * (dims[0] - 1), 0.5 * (dims[1] - 1), 0.5 * (dims[2] - 1));
    const double radius = 0.5 * std::sqrt(double(dims[0] * dims[0] + dims[1] * dims[1] +
                                                 dims[2] * dims[2]));
    // Eyes from just outside the box to far away; every fifth case has near
    // and far planes cutting the box, so no inner span may be claimed.
    const double dist = radius * (1.2 + 4.0 * u(rng));
    const double az = 6.283 * u(rng), el = 3.0 * (u(rng) - 0.5);
    const double eye[3] = {c.x + dist * std::cos(el) * std::cos(az),
                           c.y + dist * std::cos(el) * std::sin(az), c.z + dist * std::sin(el)};
    const double center[3] = {c.x + radius * (u(rng) - 0.5), c.y + radius * (u(rng) - 0.5),
                              c.z + radius * (u(rng) - 0.5)};
    const double up[3] = {0.0, 0.0, 1.0};
    const bool cut = trial % 5 == 4;
    const double zNear = cut ? dist - 0.3 * radius : std::max(0.01, dist - 1.5 * radius);
    const double zFar = cut ? dist + 0.2 * radius : dist + 1.5 * radius;
    isc_camera cam;
    if (trial % 3 == 2)
      lookAtOrtho(cam, eye, center, up, radius * (0.6 + u(rng)), double(w) / h, zNear, zFar);
    else
      lookAtPerspective(cam, eye, center, up, 20.0 + 50.0 * u(rng), double(w) / h, zNear, zFar);
    const glm::dmat4 indexToClip = mat(cam.projection) * mat(cam.view);
    const glm::dmat4 clipToIndex = glm::inverse(indexToClip);
    std::vector<int> spans(2 * size_t(h)), in(2 * size_t(h));
    screenSpans(indexToClip, glm::dvec3(0.0), glm::dvec3(dims[0] - 1, dims[1] - 1, dims[2] - 1),
                w, h, spans.data(), in.data());
    long caseInner = 0;
    for (int y = 0; y < h; ++y) {
      ASSERT_LE(in[2 * y], in[2 * y + 1]);
      if (in[2 * y] < in[2 * y + 1]) {
        // Inner pixels lie in the span.
        EXPECT_GE(in[2 * y], spans[2 * y]) << "trial " << trial << " row " << y;
        EXPECT_LE(in[2 * y + 1], spans[2 * y + 1]) << "trial " << trial << " row " << y;
      }
      for (int x = 0; x < w; ++x) {
        const bool hit = pixelMeetsBox(clipToIndex, w, h, x, y, dims);
        const bool inSpan = x >= spans[2 * y] && x < spans[2 * y + 1];
        const bool inInner = x >= in[2 * y] && x < in[2 * y + 1];
        meets += hit;
        caseInner += inInner;
        if (hit) {
          EXPECT_TRUE(inSpan) << "trial " << trial << " pixel " << x << "," << y;
        }
        if (inInner) {
          EXPECT_TRUE(hit) << "trial " << trial << " pixel " << x << "," << y;
        }
      }
    }
    if (cut) {
      EXPECT_EQ(caseInner, 0) << "trial " << trial << ": the planes cut the box";
    }
    inner += caseInner;
    innerCases += caseInner > 0;
  }
  // Not vacuous: many pixels meet their boxes, and most cases claim pixels.
  EXPECT_GT(meets, 20000);
  EXPECT_GT(inner, meets / 2);
  EXPECT_GE(innerCases, 40);
  std::printf("pixels meeting the box %ld, in inner spans %ld (%ld cases of 60)\n", meets,
              inner, innerCases);
}

}  // namespace
}  // namespace isc
