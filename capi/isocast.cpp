/// \file isocast.cpp
/// \brief The extern "C" entry points: validate handles, call the core,
/// map every exception to an isc_status. The header holds the contract.
#include <cstddef>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <memory>
#include <new>
#include <string>

#include "common/enum_bits.h"
#include "common/error.h"
#include "isocast.h"
#include "render/camera.h"
#include "render/params.h"
#include "render/renderer.h"
#include "volume/volume.h"

struct isc_volume {
  std::unique_ptr<isc::Volume> core;
};

struct isc_renderer {
  std::unique_ptr<isc::Renderer> core;
  std::string error;
};

namespace {

thread_local isc_status tLastStatus = ISC_OK;
thread_local std::string tLastMessage;
// A volume may fail calls on several threads at once (value_range and the
// limits run concurrently): each thread keeps the message of its own last
// failing volume call, and the id of that volume.
thread_local std::string tVolumeMessage;
thread_local uint64_t tVolumeMessageId = 0;

void setMessage(std::string* sink, const char* message) noexcept {
  if (!sink) return;
  try {
    *sink = message;
  } catch (...) {
    sink->clear();  // out of memory: keep an empty message, never throw
  }
}

/// Runs body, mapping exceptions to a status and a message in *sink.
template <class F>
isc_status guard(std::string* sink, F&& body) noexcept {
  try {
    body();
    return ISC_OK;
  } catch (const isc::Error& e) {
    setMessage(sink, e.what());
    return e.status();
  } catch (const std::bad_alloc&) {
    setMessage(sink, "out of memory");
    return ISC_ERROR_OUT_OF_MEMORY;
  } catch (const std::exception& e) {
    setMessage(sink, e.what());
    return ISC_ERROR_UNKNOWN;
  } catch (...) {
    setMessage(sink, "unknown internal error");
    return ISC_ERROR_UNKNOWN;
  }
}

isc_status nullArg(std::string* sink, const char* what) noexcept {
  char m[128];  // no heap: the call must not fail for want of memory
  std::snprintf(m, sizeof m, "%s is NULL", what);
  setMessage(sink, m);
  return ISC_ERROR_INVALID_ARGUMENT;
}

/// After a volume call that wrote tVolumeMessage: on failure the message
/// is v's on this thread.
isc_status volumeFailed(const isc_volume* v, isc_status st) noexcept {
  if (st != ISC_OK) tVolumeMessageId = v->core->id();
  return st;
}

}  // namespace

extern "C" {

unsigned isc_version_number(void) { return ISC_VERSION_NUMBER; }
const char* isc_version_string(void) { return ISC_VERSION_STRING; }

int isc_has_feature(int feature) {
#ifdef ISC_HAVE_OSMESA
  return feature == ISC_FEATURE_OSMESA ? 1 : 0;
#else
  (void)feature;
  return 0;
#endif
}

const char* isc_status_string(isc_status status) {
  switch (isc::enumBits(status)) {
    case ISC_OK: return "ISC_OK: success";
    case ISC_ERROR_UNKNOWN: return "ISC_ERROR_UNKNOWN: internal error";
    case ISC_ERROR_INVALID_ARGUMENT:
      return "ISC_ERROR_INVALID_ARGUMENT: invalid argument";
    case ISC_ERROR_INVALID_OPERATION:
      return "ISC_ERROR_INVALID_OPERATION: invalid operation in this state";
    case ISC_ERROR_OUT_OF_MEMORY: return "ISC_ERROR_OUT_OF_MEMORY: out of memory";
    case ISC_ERROR_UNSUPPORTED:
      return "ISC_ERROR_UNSUPPORTED: not supported by this build or version";
    case ISC_ERROR_LIMIT: return "ISC_ERROR_LIMIT: a configured limit was exceeded";
  }
  return "unknown status";
}

isc_status isc_last_status(void) { return tLastStatus; }
const char* isc_last_error_message(void) { return tLastMessage.c_str(); }

void isc_volume_desc_init(isc_volume_desc* d) {
  if (d) isc::initVolumeDesc(*d);
}

isc_volume* isc_volume_create(const isc_volume_desc* desc) {
  isc_volume* out = nullptr;
  tLastStatus = guard(&tLastMessage, [&] {
    if (!desc) isc::fail(ISC_ERROR_INVALID_ARGUMENT, "desc is NULL");
    auto handle = std::make_unique<isc_volume>();
    handle->core = isc::Volume::create(*desc);
    out = handle.release();
  });
  if (tLastStatus == ISC_OK) tLastMessage.clear();
  return out;
}

void isc_volume_destroy(isc_volume* v) { delete v; }

uint64_t isc_volume_memory_bytes(const isc_volume* v) {
  return v ? v->core->memoryBytes() + sizeof(isc_volume) : 0;
}

isc_status isc_volume_value_range(const isc_volume* v, double* lo, double* hi) {
  if (!v) return nullArg(nullptr, "volume");
  if (!lo || !hi) return volumeFailed(v, nullArg(&tVolumeMessage, "min_value or max_value"));
  const isc::Volume& c = *v->core;
  *lo = c.minStored() * c.slope() + c.intercept();
  *hi = c.maxStored() * c.slope() + c.intercept();
  return ISC_OK;
}

isc_status isc_volume_set_limit(isc_volume* v, isc_limit limit, uint64_t value) {
  if (!v) return nullArg(nullptr, "volume");
  return volumeFailed(v, guard(&tVolumeMessage, [&] {
                        v->core->setLimit(int(isc::enumBits(limit)), value);
                      }));
}

isc_status isc_volume_get_limit(const isc_volume* v, isc_limit limit, uint64_t* value) {
  if (!v) return nullArg(nullptr, "volume");
  if (!value) return volumeFailed(v, nullArg(&tVolumeMessage, "value"));
  return volumeFailed(v, guard(&tVolumeMessage, [&] {
                        *value = v->core->limit(int(isc::enumBits(limit)));
                      }));
}

const char* isc_volume_error_message(const isc_volume* v) {
  return v && tVolumeMessageId == v->core->id() ? tVolumeMessage.c_str() : "";
}

isc_status isc_camera_look_at(isc_camera* cam, const double eye[3],
                              const double center[3], const double up[3],
                              double fovy, double aspect, double zn,
                              double zf) {
  if (!cam || !eye || !center || !up) return ISC_ERROR_INVALID_ARGUMENT;
  return guard(nullptr, [&] {
    isc_camera tmp;
    isc::lookAtPerspective(tmp, eye, center, up, fovy, aspect, zn, zf);
    *cam = tmp;
  });
}

isc_status isc_camera_ortho(isc_camera* cam, const double eye[3],
                            const double center[3], const double up[3],
                            double halfHeight, double aspect, double zn,
                            double zf) {
  if (!cam || !eye || !center || !up) return ISC_ERROR_INVALID_ARGUMENT;
  return guard(nullptr, [&] {
    isc_camera tmp;
    isc::lookAtOrtho(tmp, eye, center, up, halfHeight, aspect, zn, zf);
    *cam = tmp;
  });
}

isc_renderer* isc_renderer_create(uint32_t width, uint32_t height) {
  isc_renderer* out = nullptr;
  tLastStatus = guard(&tLastMessage, [&] {
    auto handle = std::make_unique<isc_renderer>();
    handle->core = std::make_unique<isc::Renderer>(width, height);
    out = handle.release();
  });
  if (tLastStatus == ISC_OK) tLastMessage.clear();
  return out;
}

void isc_renderer_destroy(isc_renderer* r) { delete r; }

isc_status isc_renderer_set_viewport(isc_renderer* r, uint32_t w, uint32_t h) {
  if (!r) return nullArg(nullptr, "renderer");
  return guard(&r->error, [&] { r->core->setViewport(w, h); });
}

isc_status isc_renderer_set_camera(isc_renderer* r, const isc_camera* cam) {
  if (!r) return nullArg(nullptr, "renderer");
  if (!cam) return nullArg(&r->error, "camera");
  return guard(&r->error, [&] { r->core->setCamera(*cam); });
}

isc_status isc_renderer_set_isosurfaces(isc_renderer* r,
                                        const isc_isosurface* s,
                                        uint32_t count) {
  if (!r) return nullArg(nullptr, "renderer");
  return guard(&r->error, [&] { r->core->setIsosurfaces(s, count); });
}

isc_status isc_renderer_set_background(isc_renderer* r, const float rgba[4]) {
  if (!r) return nullArg(nullptr, "renderer");
  if (!rgba) return nullArg(&r->error, "rgba");
  return guard(&r->error, [&] { r->core->setBackground(rgba); });
}

isc_status isc_renderer_set_clip_planes(isc_renderer* r, const double* planes,
                                        uint32_t count) {
  if (!r) return nullArg(nullptr, "renderer");
  if (!planes && count > 0) return nullArg(&r->error, "planes");
  return guard(&r->error, [&] { r->core->setClipPlanes(planes, count); });
}

void isc_clip_box_init(isc_clip_box* box) {
  if (!box) return;
  std::memset(box, 0, sizeof *box);
  box->struct_size = sizeof *box;
  box->mode = ISC_CLIP_BOX_OFF;
  for (int i = 0; i < 4; ++i) box->box_to_world[5 * i] = 1.0;
}

isc_status isc_renderer_set_clip_box(isc_renderer* r, const isc_clip_box* box) {
  if (!r) return nullArg(nullptr, "renderer");
  return guard(&r->error, [&] { r->core->setClipBox(box); });
}

isc_status isc_renderer_set_int(isc_renderer* r, isc_param p, int32_t v) {
  if (!r) return nullArg(nullptr, "renderer");
  return guard(&r->error, [&] { r->core->setInt(int(isc::enumBits(p)), v); });
}

isc_status isc_renderer_set_float(isc_renderer* r, isc_param p, float v) {
  if (!r) return nullArg(nullptr, "renderer");
  return guard(&r->error, [&] { r->core->setFloat(int(isc::enumBits(p)), v); });
}

isc_status isc_renderer_get_int(const isc_renderer* r, isc_param p,
                                int32_t* v) {
  if (!r) return nullArg(nullptr, "renderer");
  auto* sink = const_cast<std::string*>(&r->error);
  if (!v) return nullArg(sink, "value");
  return guard(sink, [&] { *v = r->core->getInt(int(isc::enumBits(p))); });
}

isc_status isc_renderer_get_float(const isc_renderer* r, isc_param p,
                                  float* v) {
  if (!r) return nullArg(nullptr, "renderer");
  auto* sink = const_cast<std::string*>(&r->error);
  if (!v) return nullArg(sink, "value");
  return guard(sink, [&] { *v = r->core->getFloat(int(isc::enumBits(p))); });
}

isc_status isc_param_bounds(isc_param p, double* lo, double* hi, double* def,
                            int* isFloat) {
  const isc::ParamInfo* info = isc::findParam(int(isc::enumBits(p)));
  if (!info) return ISC_ERROR_INVALID_ARGUMENT;
  if (lo) *lo = info->min;
  if (hi) *hi = info->max;
  if (def) *def = info->def;
  if (isFloat) *isFloat = info->isFloat ? 1 : 0;
  return ISC_OK;
}

const char* isc_renderer_error_message(const isc_renderer* r) {
  return r ? r->error.c_str() : "";
}

uint64_t isc_renderer_memory_bytes(const isc_renderer* r) {
  if (!r) return 0;
  // The message counts only once it has left the string's inline buffer.
  const auto text = reinterpret_cast<uintptr_t>(r->error.data());
  const auto self = reinterpret_cast<uintptr_t>(&r->error);
  const bool onHeap = text < self || text >= self + sizeof r->error;
  return sizeof(isc_renderer) + r->core->memoryBytes() +
         (onHeap ? r->error.capacity() + 1 : 0);
}

void isc_frame_buffers_init(isc_frame_buffers* fb) {
  if (!fb) return;
  std::memset(fb, 0, sizeof *fb);
  fb->struct_size = sizeof *fb;
  fb->depth_mode = ISC_DEPTH_WINDOW_Z;
}

void isc_frame_stats_init(isc_frame_stats* s) {
  if (!s) return;
  std::memset(s, 0, sizeof *s);
  s->struct_size = sizeof *s;
}

isc_status isc_renderer_render(isc_renderer* r, const isc_volume* v,
                               const isc_frame_buffers* fb,
                               isc_frame_stats* stats) {
  if (!r) return nullArg(nullptr, "renderer");
  if (!v) return nullArg(&r->error, "volume");
  if (!fb) return nullArg(&r->error, "fb");
  // A caller built against v0.2 passes the struct without the host depth.
  constexpr uint32_t kV02Size = offsetof(isc_frame_buffers, host_depth);
  isc_frame_buffers full;
  isc_frame_buffers_init(&full);
  if (fb->struct_size == kV02Size) {
    std::memcpy(&full, fb, kV02Size);
    full.struct_size = sizeof full;
  } else if (fb->struct_size == sizeof full) {
    full = *fb;
  } else {
    full.struct_size = fb->struct_size;  // refused by render(), nothing past it read
  }
  return guard(&r->error, [&] { r->core->render(*v->core, full, stats); });
}

void isc_pick_result_init(isc_pick_result* result) {
  if (!result) return;
  std::memset(result, 0, sizeof *result);
  result->struct_size = sizeof *result;
}

isc_status isc_renderer_pick(isc_renderer* r, const isc_volume* v, uint32_t x,
                             uint32_t y, isc_pick_result* result) {
  if (!r) return nullArg(nullptr, "renderer");
  if (!v) return nullArg(&r->error, "volume");
  if (!result) return nullArg(&r->error, "result");
  return guard(&r->error, [&] { r->core->pick(*v->core, x, y, *result); });
}

}  // extern "C"
