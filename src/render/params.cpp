/// \file params.cpp
#include "render/params.h"

namespace isc {

namespace {
const ParamInfo kParams[] = {
    {ISC_PARAM_METHOD, "method", false, 0, 4, ISC_METHOD_MINMAX},
    {ISC_PARAM_INTERSECT, "intersect", false, 0, 3, ISC_INTERSECT_EXACT},
    {ISC_PARAM_SECANT_STEPS, "secant_steps", false, 1, 16, 2},
    {ISC_PARAM_STEP, "step", true, 1.0 / 64.0, 16, 1},
    {ISC_PARAM_MINMAX_NODE, "minmax_node", false, 2, 64, 4},
    {ISC_PARAM_MINMAX_BETA, "minmax_beta", true, 0, 64, 0},
    {ISC_PARAM_THREADS, "threads", false, 0, 256, 0},
    {ISC_PARAM_BRICK, "brick", false, 0, 2, ISC_BRICK_AUTO},
    {ISC_PARAM_OPACITY_THRESHOLD, "opacity_threshold", true, 0, 1, 0.95},
    {ISC_PARAM_POLY_BACKEND, "poly_backend", false, 0, 1, ISC_POLY_CPU},
    {ISC_PARAM_BSURF_BLOCK, "bsurf_block", false, 1, 16, 2},
    {ISC_PARAM_BSURF_MARGIN, "bsurf_margin", true, 0, 1024, 4},
    {ISC_PARAM_BSURF_MAX_ANGLE, "bsurf_max_angle", true, 0, 180, 30},
    {ISC_PARAM_PARC_CELL, "parc_cell", false, 2, 16, 4},
    {ISC_PARAM_BSURF_CUT_VIEWS, "bsurf_cut_views", false, 0, 1, 0},
    {ISC_PARAM_AMBIENT, "ambient", true, 0, 1, 0.15},
    {ISC_PARAM_DIFFUSE, "diffuse", true, 0, 1, 0.75},
    {ISC_PARAM_SPECULAR, "specular", true, 0, 1, 0.25},
    {ISC_PARAM_SHININESS, "shininess", true, 1, 1024, 32},
    {ISC_PARAM_CAP, "cap", false, 0, 1, 1},
    {ISC_PARAM_CAP_LEVEL, "cap_level", true, -1e30, 1e30, 0},
    {ISC_PARAM_CAP_WIDTH, "cap_width", true, 0, 1e30, 0},
};
}  // namespace

const ParamInfo* findParam(int id) noexcept {
  for (const ParamInfo& p : kParams)
    if (p.id == id) return &p;
  return nullptr;
}

}  // namespace isc
