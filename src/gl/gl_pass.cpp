/// \file gl_pass.cpp
/// \brief OSMesa + OpenGL 1.x: glMatrixMode/glLoadMatrixd, vertex arrays,
/// glDepthFunc, glColorMask, glFrontFace/glCullFace,
/// glReadPixels(GL_DEPTH_COMPONENT, GL_FLOAT).
#include "gl/gl_pass.h"

#include "common/error.h"
#include "common/scaled_vec.h"

#ifdef ISC_HAVE_OSMESA
#include <GL/osmesa.h>
#include <GL/gl.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

namespace isc {

struct GlPass::Impl {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> color;  // the RGBA buffer OSMesa requires
  int width = 0, height = 0;
  // The binding this thread had before begin(), put back by end().
  bool bound = false;
  OSMesaContext prev = nullptr;
  void* prevBuffer = nullptr;
  GLint prevWidth = 0, prevHeight = 0, prevType = 0;
  ~Impl() {
    if (context) OSMesaDestroyContext(context);
  }
};

GlPass::GlPass() = default;
GlPass::~GlPass() = default;

bool GlPass::available() noexcept { return true; }

void GlPass::begin(int width, int height, const double matrix[16],
                   double clearDepth, bool greater) {
  if (!mImpl) mImpl = std::make_unique<Impl>();
  Impl& g = *mImpl;
  if (!g.bound) {
    // OSMesa binds a context to the calling thread until another is bound:
    // the caller's own, if any, is noted here and restored by end().
    g.prev = OSMesaGetCurrentContext();
    GLint format = 0;
    if (!g.prev || !OSMesaGetColorBuffer(g.prev, &g.prevWidth, &g.prevHeight, &format,
                                         &g.prevBuffer))
      g.prev = nullptr;
    if (g.prev) OSMesaGetIntegerv(OSMESA_TYPE, &g.prevType);
    g.bound = true;
  }
  if (width != g.width || height != g.height) {
    // The new size's colour buffer first: if it cannot be had, the context
    // of the old size stays (a new one costs llvmpipe about a second).
    std::vector<unsigned char> color(size_t(width) * size_t(height) * 4, 0);
    // Mesa keeps the framebuffer of every size a context was bound at
    // until the context goes (about 5 MiB per change at 1000 x 700): a new
    // size gets a new context. This one is bound on no thread (end()).
    if (g.context) OSMesaDestroyContext(g.context);
    g.context = nullptr;
    g.color.swap(color);
    g.width = width;
    g.height = height;
  }
  if (!g.context) {
    g.context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
    if (!g.context)
      fail(ISC_ERROR_UNSUPPORTED, "OpenGL backend: OSMesaCreateContextExt failed (24-bit depth)");
  }
  if (!OSMesaMakeCurrent(g.context, g.color.data(), GL_UNSIGNED_BYTE, width,
                         height))
    fail(ISC_ERROR_UNSUPPORTED, "OpenGL backend: OSMesaMakeCurrent failed (%dx%d)", width, height);
  // Mesa binds even when it cannot allocate the depth buffer, and then
  // reads back nothing without an error.
  GLint dw = 0, dh = 0, bytes = 0;
  void* depth = nullptr;
  if (!OSMesaGetDepthBuffer(g.context, &dw, &dh, &bytes, &depth) || !depth || dw != width ||
      dh != height)
    fail(ISC_ERROR_OUT_OF_MEMORY, "OpenGL backend: no %dx%d depth buffer (out of memory)",
         width, height);
  glViewport(0, 0, width, height);
  // Mesa keeps matrices in float: one that scales with world units (a
  // perspective index-to-clip at spacings of 1e-40 or 1e40) would become 0
  // or inf and clip every face. Clip coordinates are homogeneous, so the
  // matrix scaled to a largest entry in [0.5, 1) clips and projects the
  // same; by a power of two, so that float sees the same digits.
  glm::dmat4 m;
  std::memcpy(&m[0][0], matrix, sizeof m);  // column-major, as OpenGL's
  const glm::dmat4 scaled = unitScaled(m);
  glMatrixMode(GL_PROJECTION);
  glLoadMatrixd(&scaled[0][0]);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  glDisable(GL_CULL_FACE);
  glDisable(GL_LIGHTING);
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  glEnable(GL_DEPTH_TEST);
  glDepthMask(GL_TRUE);
  glDepthFunc(greater ? GL_GREATER : GL_LESS);
  glClearDepth(clearDepth);
  glClear(GL_DEPTH_BUFFER_BIT);
  glEnableClientState(GL_VERTEX_ARRAY);
}

void GlPass::end() noexcept {
  if (!mImpl || !mImpl->bound) return;
  Impl& g = *mImpl;
  g.bound = false;
  // Unbound, the context is current on no thread, so it may be used or
  // destroyed on any other; the caller's binding comes back.
  if (!g.prev || !OSMesaMakeCurrent(g.prev, g.prevBuffer, GLenum(g.prevType), g.prevWidth,
                                    g.prevHeight))
    OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
  g.prev = nullptr;
}

void GlPass::cullBack(int frontSign) noexcept {
  if (frontSign == 0) {
    glDisable(GL_CULL_FACE);
    return;
  }
  glFrontFace(frontSign > 0 ? GL_CCW : GL_CW);
  glCullFace(GL_BACK);
  glEnable(GL_CULL_FACE);
}

void GlPass::drawQuads(const float* xyz, size_t count) noexcept {
  if (count == 0) return;
  glVertexPointer(3, GL_FLOAT, 0, xyz);
  glDrawArrays(GL_QUADS, 0, GLsizei(count * 4));
}

void GlPass::readDepth(float* out) noexcept {
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(0, 0, mImpl->width, mImpl->height, GL_DEPTH_COMPONENT, GL_FLOAT,
               out);
}

void GlPass::finish() noexcept { glFinish(); }

uint64_t GlPass::memoryBytes() const noexcept {
  return mImpl ? sizeof(Impl) + mImpl->color.capacity() : 0;
}

}  // namespace isc

#else  // built without OSMesa: the renderer never gets past begin()

namespace isc {
struct GlPass::Impl {};
GlPass::GlPass() = default;
GlPass::~GlPass() = default;
bool GlPass::available() noexcept { return false; }
void GlPass::begin(int, int, const double*, double, bool) {
  fail(ISC_ERROR_UNSUPPORTED, "this library was built without OSMesa");
}
void GlPass::end() noexcept {}
void GlPass::cullBack(int) noexcept {}
void GlPass::drawQuads(const float*, size_t) noexcept {}
void GlPass::readDepth(float*) noexcept {}
void GlPass::finish() noexcept {}
uint64_t GlPass::memoryBytes() const noexcept { return 0; }
}  // namespace isc

#endif
