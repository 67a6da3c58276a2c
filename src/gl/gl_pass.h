/// \file gl_pass.h
/// \brief The OpenGL polygon backend: an OSMesa context (24-bit depth)
/// owned by one renderer, created on first use, drawing quads with
/// OpenGL 1.x fixed-function calls only and reading the depth back.
/// No GL header leaks out of src/gl/.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

namespace isc {

class GlPass;

/// Ends a GL pass however its scope is left (GlPass::end()).
struct GlBinding {
  GlPass& gl;
  ~GlBinding();
};

class GlPass {
 public:
  GlPass();
  ~GlPass();
  GlPass(const GlPass&) = delete;
  GlPass& operator=(const GlPass&) = delete;

  /// True when the library was built with OSMesa.
  static bool available() noexcept;

  /// Makes the context current on this thread with a width x height
  /// framebuffer (created, or re-created at a new size, here; throws
  /// isc::Error on failure: ISC_ERROR_UNSUPPORTED without a context,
  /// ISC_ERROR_OUT_OF_MEMORY without a depth buffer),
  /// loads the column-major 4x4 projection (vertices are then given in
  /// the coordinates it maps to clip space), clears depth to clearDepth
  /// and sets the test to LESS (greater == false) or GREATER.
  void begin(int width, int height, const double matrix[16], double clearDepth,
             bool greater);
  /// Puts back the binding this thread had before the first begin() since
  /// the last end() (none: unbinds), so that the context is current on no
  /// thread between passes and the caller's own OSMesa context survives a
  /// frame. Every pass calls it, also when begin() threw (GlBinding).
  void end() noexcept;
  /// Culls the quads drawn after it (until the next begin()) whose window
  /// winding is clockwise (frontSign > 0) or counter-clockwise (< 0); 0
  /// draws both sides, as begin() leaves it.
  void cullBack(int frontSign) noexcept;
  /// Draws quads: xyz holds 4 * count vertices of 3 floats.
  void drawQuads(const float* xyz, size_t count) noexcept;
  /// Reads the depth buffer (row 0 at the bottom) into width*height floats.
  void readDepth(float* out) noexcept;
  /// Blocks until GL is done (so that timings are honest).
  void finish() noexcept;
  /// Heap bytes this object allocated itself: its state and the colour
  /// buffer handed to OSMesaMakeCurrent (not what Mesa allocates inside
  /// the context, such as its depth buffer). 0 before the first begin().
  uint64_t memoryBytes() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> mImpl;
};

inline GlBinding::~GlBinding() { gl.end(); }

}  // namespace isc
