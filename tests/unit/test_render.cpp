/// \file test_render.cpp
/// \brief Camera helpers match the OpenGL formulas, and the parameter table
/// is consistent with the renderer's defaults.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/glm.hpp>

#include "common/error.h"
#include "render/camera.h"
#include "render/params.h"
#include "render/renderer.h"
#include "unit_util.h"

namespace isc {
namespace {

using test::mat;

TEST(Camera, LookAtPutsTheCenterOnTheAxisAtTheRightDepth) {
  isc_camera cam;
  const double eye[3] = {10, -20, 5}, center[3] = {1, 2, 3}, up[3] = {0, 0, 1};
  lookAtPerspective(cam, eye, center, up, 40.0, 1.5, 0.5, 500.0);
  const glm::dmat4 v = mat(cam.view), p = mat(cam.projection);
  const glm::dvec4 c = v * glm::dvec4(1, 2, 3, 1);
  const double dist = std::sqrt(81.0 + 484.0 + 4.0);
  EXPECT_NEAR(c.x, 0.0, 1e-12);
  EXPECT_NEAR(c.y, 0.0, 1e-12);
  EXPECT_NEAR(c.z, -dist, 1e-12);
  // Near and far planes map to window depths 0 and 1.
  for (double z : {0.5, 500.0}) {
    const glm::dvec4 clip = p * glm::dvec4(0, 0, -z, 1);
    EXPECT_NEAR(0.5 * clip.z / clip.w + 0.5, z == 0.5 ? 0.0 : 1.0, 1e-12);
  }
  // fovy: a point at the top edge of the view maps to ndc y = 1.
  const double t = std::tan(20.0 * M_PI / 180.0);
  const glm::dvec4 top = p * glm::dvec4(0, t * 10.0, -10.0, 1);
  EXPECT_NEAR(top.y / top.w, 1.0, 1e-12);
  const glm::dvec4 right = p * glm::dvec4(1.5 * t * 10.0, 0, -10.0, 1);
  EXPECT_NEAR(right.x / right.w, 1.0, 1e-12);
}

TEST(Camera, OrthoAndDegenerateInputs) {
  isc_camera cam;
  const double eye[3] = {0, 0, 10}, center[3] = {0, 0, 0}, up[3] = {0, 1, 0};
  lookAtOrtho(cam, eye, center, up, 2.0, 2.0, -5.0, 20.0);
  const glm::dmat4 vp = mat(cam.projection) * mat(cam.view);
  const glm::dvec4 q = vp * glm::dvec4(4, 2, 0, 1);
  EXPECT_NEAR(q.x, 1.0, 1e-12);
  EXPECT_NEAR(q.y, 1.0, 1e-12);
  EXPECT_THROW(lookAtOrtho(cam, eye, eye, up, 2.0, 1.0, 0.0, 1.0), Error);
  const double along[3] = {0, 0, 1};
  EXPECT_THROW(lookAtPerspective(cam, eye, center, along, 30, 1, 1, 10), Error);
  EXPECT_THROW(lookAtPerspective(cam, eye, center, up, 180, 1, 1, 10), Error);
  EXPECT_THROW(lookAtPerspective(cam, eye, center, up, 30, 1, 10, 1), Error);
}

TEST(Params, TableMatchesTheRendererDefaults) {
  Renderer r(4, 4);
  for (int id = 0; id < 1000; ++id) {
    const ParamInfo* info = findParam(id);
    if (!info) continue;
    EXPECT_LE(info->min, info->def) << info->name;
    EXPECT_LE(info->def, info->max) << info->name;
    if (info->isFloat)
      EXPECT_FLOAT_EQ(r.getFloat(info->id), float(info->def)) << info->name;
    else
      EXPECT_EQ(r.getInt(info->id), int32_t(info->def)) << info->name;
  }
}

}  // namespace
}  // namespace isc
