/**
 * \file isocast.h
 * \brief isocast: CPU ray casting of isosurfaces in CT/MR volumes (C99 API).
 *
 * isocast renders the isosurfaces of a scalar volume by ray casting on the
 * CPU. The caller hands over a voxel buffer and caller-owned output buffers
 * and gets an RGBA8 image and a depth buffer back.
 *
 * Usage, in short:
 *
 *     isc_volume_desc vd;
 *     isc_volume_desc_init(&vd);
 *     vd.type = ISC_VOXEL_UINT8; vd.data = voxels;
 *     vd.dims[0] = 256; vd.dims[1] = 256; vd.dims[2] = 200;
 *     isc_volume *vol = isc_volume_create(&vd);
 *     if (!vol) fprintf(stderr, "%s\n", isc_last_error_message());
 *
 *     isc_renderer *r = isc_renderer_create(512, 512);
 *     isc_camera cam;
 *     isc_camera_look_at(&cam, eye, center, up, 30.0, 1.0, 1.0, 2000.0);
 *     isc_renderer_set_camera(r, &cam);
 *     isc_isosurface s = { 83.0f, { 1.0f, 1.0f, 0.9f, 1.0f } };
 *     isc_renderer_set_isosurfaces(r, &s, 1);
 *
 *     isc_frame_buffers fb;
 *     isc_frame_buffers_init(&fb);
 *     fb.rgba = pixels; fb.rgba_pitch = 512 * 4;
 *     isc_status st = isc_renderer_render(r, vol, &fb, NULL);
 *
 * Conventions (see also docs/api.md):
 *  - Index space: voxel (i,j,k) sits at integer coordinates; the domain is
 *    [0,nx-1]x[0,ny-1]x[0,nz-1]; inside cell (i,j,k) the field is the
 *    trilinear interpolant of its 8 corner voxels.
 *  - World space: p_world = M * (i,j,k,1); M defaults to diag(spacing) with
 *    the origin added as translation.
 *  - Camera: OpenGL conventions. A view matrix (world to eye, the eye looks
 *    down -z) and a projection matrix (eye to clip), column-major double[16];
 *    pixel (x,y) has its centre at (x+0.5, y+0.5) in window coordinates.
 *  - Image: RGBA8, straight alpha, alpha = accumulated opacity composited over
 *    the background. Rows top-down unless ISC_FRAME_BOTTOM_UP is set.
 *  - Depth: either GL window z in [0,1] under the camera's projection
 *    (1.0 = no surface) or linear eye depth -z_eye in world units
 *    (+inf = no surface): the depth of the first surface hit. A view whose
 *    last row is (0, 0, 0, k) is the same camera as its affine 1/k
 *    multiple, and z_eye is divided by k; a raw projective view (another
 *    last row) gives -z of the homogeneous eye point, undivided.
 *  - Steps, node sizes and margins are measured in voxels (index space).
 *  - A ray is traced between the near and far planes, clipped to the box
 *    [0,nx-1]x[0,ny-1]x[0,nz-1]; surfaces outside near..far are not shown.
 *    It shows the first point where the field crosses the isovalue in either
 *    direction: a ray that enters the box already inside the solid
 *    (value >= isovalue) shows where it first leaves it.
 *
 * Errors: every call that can fail returns an ::isc_status (ISC_OK == 0).
 * A failed call changes nothing: objects keep their state and no output the
 * caller owns is written. A renderer keeps the message of its last error
 * (isc_renderer_error_message()); a volume, which many threads may use at
 * once, keeps one per thread (isc_volume_error_message(): the calling
 * thread's last failing volume call, if it was on that volume); creation
 * failures leave theirs in per-thread state read by isc_last_status() and
 * isc_last_error_message(). No C++ exception ever leaves the library.
 *
 * Thread safety (tested by tests/capi/test_thread_rules.cpp, also under
 * ThreadSanitizer: make tsan-test):
 *  - A volume is immutable after creation and may be used by any number of
 *    renderers on any number of threads at once: renders, value_range,
 *    memory_bytes and set/get_limit may all run concurrently on it. Maps
 *    built lazily for it are built once, whichever render asks first.
 *  - A renderer may be driven by one thread at a time; calls on different
 *    renderers may run concurrently.
 *  - isc_volume_destroy() and isc_renderer_destroy() must not run while
 *    another call uses the same handle (for a volume: while any renderer
 *    renders it).
 *  - A renderer's error message belongs to that renderer: read it on the
 *    thread driving it. A volume's is kept per thread (the calling
 *    thread's last failing call on it). isc_last_status() and
 *    isc_last_error_message() are per thread.
 *  - Each renderer owns its worker threads; they are started by
 *    isc_renderer_create() and again when the thread count changes, never
 *    per frame.
 *  - Functions without a handle (version, status strings, feature and
 *    parameter queries, camera helpers, the _init functions) may be called
 *    from any thread at any time.
 */
#ifndef ISOCAST_H
#define ISOCAST_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(ISC_BUILDING_LIBRARY) && defined(__GNUC__)
#define ISC_API __attribute__((visibility("default")))
#else
#define ISC_API
#endif

/* ======================================================================== */
/*  Version                                                                 */
/* ======================================================================== */

/** Major version: changes only with an ABI break. */
#define ISC_VERSION_MAJOR 0
/** Minor version: new API, ABI compatible. */
#define ISC_VERSION_MINOR 4
/** Patch version: fixes only. */
#define ISC_VERSION_PATCH 0
/** MAJOR*10000 + MINOR*100 + PATCH of this header. */
#define ISC_VERSION_NUMBER \
  (ISC_VERSION_MAJOR * 10000 + ISC_VERSION_MINOR * 100 + ISC_VERSION_PATCH)
/** The version of this header as "MAJOR.MINOR.PATCH". */
#define ISC_VERSION_STRING "0.4.0"

/**
 * \brief The version number of the linked library (same encoding as
 *        ISC_VERSION_NUMBER); compare it with the header's to detect a
 *        mismatched shared library. Thread-safe. Since v0.1.
 */
ISC_API unsigned isc_version_number(void);

/** \brief The linked library's version as a static string. Since v0.1. */
ISC_API const char *isc_version_string(void);

/** \brief Optional parts chosen when the library was built. */
typedef enum isc_feature {
  /** OpenGL through OSMesa: ISC_POLY_GL is available. */
  ISC_FEATURE_OSMESA = 1
} isc_feature;

/** \brief 1 if the linked library has the feature, else 0 (also for an
 *         unknown value). Thread-safe. Since v0.2. */
ISC_API int isc_has_feature(int feature);

/* ======================================================================== */
/*  Status codes                                                            */
/* ======================================================================== */

/**
 * \brief Result of every call that can fail. Values are explicit and never
 *        renumbered.
 */
typedef enum isc_status {
  /** Success. */
  ISC_OK = 0,
  /** An internal error the library did not expect (a bug: please report). */
  ISC_ERROR_UNKNOWN = 1,
  /** A NULL pointer, out-of-range value, bad dims/strides/matrix, a non-finite
   *  number or an output buffer that is too small. */
  ISC_ERROR_INVALID_ARGUMENT = 2,
  /** The call is valid but not in the object's current state (e.g. rendering
   *  with no isosurface set). */
  ISC_ERROR_INVALID_OPERATION = 3,
  /** Memory could not be allocated. */
  ISC_ERROR_OUT_OF_MEMORY = 4,
  /** The feature exists in the API but not in this build, or not on this
   *  machine (ISC_POLY_GL in a build without OSMesa, or when OSMesa cannot
   *  make a context). */
  ISC_ERROR_UNSUPPORTED = 5,
  /** The input exceeds a configured limit (ISC_LIMIT_*). */
  ISC_ERROR_LIMIT = 6
} isc_status;

/**
 * \brief A static, human-readable name for a status code: its enum name
 *        and meaning ("ISC_OK: success", "ISC_ERROR_INVALID_ARGUMENT:
 *        invalid argument", ...). Unknown codes give "unknown status".
 *        Never NULL. Thread-safe. Since v0.1.
 */
ISC_API const char *isc_status_string(isc_status status);

/**
 * \brief The status of the last failed handle-creating call
 *        (isc_volume_create(), isc_renderer_create()) on this thread,
 *        ISC_OK after a successful one. Since v0.1.
 */
ISC_API isc_status isc_last_status(void);

/**
 * \brief The message of the last failed handle-creating call on this
 *        thread ("" after a successful one). The string is owned by the
 *        library and valid until the next create call on this thread.
 *        Never NULL. Since v0.1.
 */
ISC_API const char *isc_last_error_message(void);

/* ======================================================================== */
/*  Limits                                                                  */
/* ======================================================================== */

/** Largest accepted size of one volume axis. */
#define ISC_MAX_DIM 65536u
/** Largest accepted viewport side. */
#define ISC_MAX_VIEWPORT 16384u
/** Largest number of isosurfaces per renderer. */
#define ISC_MAX_ISOSURFACES 16u
/** Largest number of clip planes per renderer. Since v0.3. */
#define ISC_MAX_CLIP_PLANES 6u
/** Default cap on the voxels of one volume (isc_volume_desc.max_voxels). */
#define ISC_DEFAULT_MAX_VOXELS (1ull << 34)
/** Default cap on the bytes the library may hold for one volume
 *  (ISC_LIMIT_MAX_MEMORY): 64 GiB. Since v0.2. */
#define ISC_DEFAULT_MAX_MEMORY (1ull << 36)

/* ======================================================================== */
/*  Volume                                                                  */
/* ======================================================================== */

/** \brief An immutable voxel volume; shareable across renderers and threads. */
typedef struct isc_volume isc_volume;

/** \brief Voxel storage types. */
typedef enum isc_voxel_type {
  ISC_VOXEL_UINT8 = 1,
  ISC_VOXEL_INT16 = 2,
  ISC_VOXEL_UINT16 = 3,
  ISC_VOXEL_FLOAT32 = 4
} isc_voxel_type;

/** \brief isc_volume_desc.flags bits. */
typedef enum isc_volume_flags {
  /** Copy the voxels into library-owned memory (packed, x fastest); the
   *  caller's buffer may be freed after create. Default: zero-copy, the
   *  caller's buffer must outlive the volume and must not change. */
  ISC_VOLUME_COPY = 1u << 0,
  /** Build the default min-max map (the default node size) at create
   *  instead of at the first render that needs it. */
  ISC_VOLUME_PREBUILD = 1u << 1,
  /** index_to_world holds a full matrix; spacing and origin are ignored. */
  ISC_VOLUME_MATRIX = 1u << 2
} isc_volume_flags;

/**
 * \brief Describes a volume. Fill with isc_volume_desc_init() first, then set
 *        the fields; fields added in later versions get defaults there.
 */
typedef struct isc_volume_desc {
  /** sizeof(isc_volume_desc), set by isc_volume_desc_init(); any other
   *  value is INVALID_ARGUMENT in this version. */
  uint32_t struct_size;
  /** Voxel type. No default: must be set. */
  isc_voxel_type type;
  /** Voxel (0,0,0). Not owned (see ISC_VOLUME_COPY). Must not be NULL. */
  const void *data;
  /** Size of the buffer at data in bytes, or 0 if unknown. When non-zero the
   *  volume's addressed extent must fit in it (else INVALID_ARGUMENT). */
  uint64_t data_bytes;
  /** Voxels along x, y, z: each in [1, ISC_MAX_DIM]. */
  uint64_t dims[3];
  /** Byte distance between neighbouring voxels along x, y, z. All three 0
   *  (default) means packed: sizeof(type), dims[0]*strides[0],
   *  dims[1]*strides[1]. Otherwise all three must be > 0 (mixing 0 and
   *  non-zero is INVALID_ARGUMENT); any axis order, row and slice padding and
   *  unaligned strides are allowed as long as the axes nest: taken by
   *  increasing stride, each stride is at least the bytes the faster axes
   *  span (their (dims - 1) * stride summed, plus the voxel's size), so no
   *  two voxels overlap. Axes that interleave without overlapping (strides
   *  2 and 3 over 3 x 2 uint8 voxels) are INVALID_ARGUMENT too. */
  int64_t strides[3];
  /** Voxel spacing in world units (default 1,1,1); each finite and > 0,
   *  and together invertible in double precision (spacings of 1e-110 on
   *  every axis, a determinant of 1e-330, are INVALID_ARGUMENT). */
  double spacing[3];
  /** World position of voxel (0,0,0) (default 0,0,0). */
  double origin[3];
  /** Column-major 4x4 index-to-world matrix, used when ISC_VOLUME_MATRIX is
   *  set. Must be affine (last row 0 0 0 1), finite and invertible (its
   *  columns independent to 1e-12 of their lengths, its inverse finite). */
  double index_to_world[16];
  /** Stored value s means s * rescale_slope + rescale_intercept (e.g. HU).
   *  Isovalues are given in rescaled units. Defaults 1 and 0; the slope must
   *  be finite and > 0. */
  double rescale_slope;
  double rescale_intercept;
  /** ISC_VOLUME_* bits; default 0. Unknown bits are INVALID_ARGUMENT. */
  uint32_t flags;
  /** Largest accepted dims[0]*dims[1]*dims[2] (default
   *  ISC_DEFAULT_MAX_VOXELS); more gives ISC_ERROR_LIMIT. */
  uint64_t max_voxels;
} isc_volume_desc;

/**
 * \brief Fills *desc with defaults (struct_size set, packed strides, unit
 *        spacing, identity rescale, no flags). desc NULL: no-op. Since v0.1.
 */
ISC_API void isc_volume_desc_init(isc_volume_desc *desc);

/**
 * \brief Creates a volume from desc (which is copied, not kept).
 * \return the handle, or NULL: then isc_last_status() is
 *   ISC_ERROR_INVALID_ARGUMENT (NULL desc or data, bad struct_size, type,
 *   dims, strides, spacing, matrix or rescale, or data_bytes too small),
 *   ISC_ERROR_LIMIT (more than max_voxels voxels) or
 *   ISC_ERROR_OUT_OF_MEMORY; isc_last_error_message() says why.
 * The caller owns the handle: isc_volume_destroy(). Thread-safe. Since v0.1.
 */
ISC_API isc_volume *isc_volume_create(const isc_volume_desc *desc);

/**
 * \brief Destroys a volume. NULL is a no-op. No renderer may be rendering
 *        it during the call. Since v0.1.
 */
ISC_API void isc_volume_destroy(isc_volume *volume);

/**
 * \brief Bytes the library holds for this volume: copied voxels (when
 *        ISC_VOLUME_COPY), min-max maps and bricked copies built so far,
 *        and the handle itself;
 *        the caller's zero-copy buffer is not counted. 0 for NULL.
 *        Thread-safe. Since v0.1.
 */
ISC_API uint64_t isc_volume_memory_bytes(const isc_volume *volume);

/**
 * \brief The smallest and largest voxel value, in rescaled units. NaN
 *        voxels are left out (a volume of NaN only gives 0 rescaled, twice);
 *        infinite ones count.
 * \return ISC_ERROR_INVALID_ARGUMENT if any pointer is NULL. Since v0.1.
 */
ISC_API isc_status isc_volume_value_range(const isc_volume *volume,
                                          double *min_value,
                                          double *max_value);

/** \brief Limits of one volume (isc_volume_set_limit()). Explicit values,
 *         never renumbered. Since v0.2. */
typedef enum isc_limit {
  /** Bytes the library may hold for the volume, as isc_volume_memory_bytes()
   *  counts them, including what building a structure needs at its peak
   *  (estimated from above): a min-max map or bricked copy that
   *  would pass it is not built, and the render that needs it fails with
   *  ISC_ERROR_LIMIT instead of ISC_ERROR_OUT_OF_MEMORY. Structures built
   *  before the limit was lowered are kept. Default ISC_DEFAULT_MAX_MEMORY.
   *  The macrocell ranges and faces a renderer builds for the volume with
   *  ISC_METHOD_PARC are bounded by it too, with what the volume holds,
   *  though the renderer keeps them (isc_renderer_memory_bytes() counts
   *  them; since v0.4).
   *  The copy made by ISC_VOLUME_COPY is bounded by max_voxels instead
   *  (it is made at create, before any limit can be set). */
  ISC_LIMIT_MAX_MEMORY = 1
} isc_limit;

/**
 * \brief Sets a limit of the volume. value 0 restores the default. May be
 *        called while renderers use the volume (later builds see it).
 * \return ISC_ERROR_INVALID_ARGUMENT for a NULL volume or an unknown limit
 *   (the volume keeps its limits). Thread-safe. Since v0.2.
 */
ISC_API isc_status isc_volume_set_limit(isc_volume *volume, isc_limit limit,
                                        uint64_t value);

/**
 * \brief Reads a limit of the volume into *value.
 * \return ISC_ERROR_INVALID_ARGUMENT for a NULL pointer or an unknown limit
 *   (*value is then unchanged). Thread-safe. Since v0.2.
 */
ISC_API isc_status isc_volume_get_limit(const isc_volume *volume,
                                        isc_limit limit, uint64_t *value);

/**
 * \brief The message of the calling thread's last failing call on this
 *        volume ("" if its last failing volume call was on another volume,
 *        or none). A volume may be used on several threads at once, so
 *        each thread keeps its own: owned by the library, valid until that
 *        thread's next failing volume call. NULL volume gives "".
 *        Since v0.1 (per thread since v0.4).
 */
ISC_API const char *isc_volume_error_message(const isc_volume *volume);

/* ======================================================================== */
/*  Camera                                                                  */
/* ======================================================================== */

/** \brief View and projection matrices, OpenGL conventions, column-major. */
typedef struct isc_camera {
  /** World to eye; the eye looks down -z. */
  double view[16];
  /** Eye to clip (as glFrustum/glOrtho/gluPerspective build it). */
  double projection[16];
} isc_camera;

/**
 * \brief Builds a perspective camera like gluLookAt + gluPerspective.
 * \param fovy_degrees vertical field of view, in (0, 180).
 * \param aspect width / height, > 0.
 * \param z_near, z_far clip distances, 0 < z_near < z_far.
 * \return ISC_ERROR_INVALID_ARGUMENT for NULL pointers, non-finite values,
 *   eye == center, up parallel to the view direction, bad fovy, aspect,
 *   near or far, or values so large or small that the matrices would not
 *   be finite or the projection would scale x or y by 0; *camera is then
 *   left unchanged. Thread-safe. Since v0.1.
 */
ISC_API isc_status isc_camera_look_at(isc_camera *camera, const double eye[3],
                                      const double center[3],
                                      const double up[3], double fovy_degrees,
                                      double aspect, double z_near,
                                      double z_far);

/**
 * \brief Builds an orthographic camera like gluLookAt + glOrtho.
 * \param half_height half the height of the view volume in world units (> 0);
 *        its half width is half_height * aspect.
 * \return as isc_camera_look_at() (z_near may be <= 0 but < z_far).
 *   Thread-safe. Since v0.1.
 */
ISC_API isc_status isc_camera_ortho(isc_camera *camera, const double eye[3],
                                    const double center[3], const double up[3],
                                    double half_height, double aspect,
                                    double z_near, double z_far);

/* ======================================================================== */
/*  Renderer                                                                */
/* ======================================================================== */

/** \brief One view: viewport, camera, isosurfaces, method and knobs. */
typedef struct isc_renderer isc_renderer;

/** \brief Rendering methods (ISC_PARAM_METHOD). */
typedef enum isc_method {
  /** Fixed step from box entry to exit, no skipping (the paper's case 1). */
  ISC_METHOD_BRUTE = 0,
  /** Hierarchical LF min-max map skipping (the paper's section 4). */
  ISC_METHOD_MINMAX = 1,
  /** Polygon-assisted ray casting (Sobierajski and Avila; the paper's
   *  case 2): rays sample only between the nearest front face and the
   *  farthest back face of the macrocells whose range holds the isovalue. */
  ISC_METHOD_PARC = 2,
  /** Image-space bounding surface (the paper's case 3): each ray starts
   *  where the surface built from the previous frame's depth says, then
   *  samples without skipping. See docs/bsurf.md. */
  ISC_METHOD_ISBS = 3,
  /** Bounding surface + min-max skipping + bricked voxels (case 4). */
  ISC_METHOD_ISBS_FULL = 4
} isc_method;

/** \brief How a crossing between two samples is located (ISC_PARAM_INTERSECT). */
typedef enum isc_intersect {
  /** The first sample past the isovalue (as VTK's sampled ray cast). */
  ISC_INTERSECT_SAMPLE = 0,
  /** One linear interpolation between the bracketing samples (the paper). */
  ISC_INTERSECT_LINEAR = 1,
  /** ISC_PARAM_SECANT_STEPS false-position refinements of the bracket. */
  ISC_INTERSECT_SECANT = 2,
  /** The first root of the exact trilinear field along the ray, cell by
   *  cell (cubic split at its extrema: two crossings in a cell are found). */
  ISC_INTERSECT_EXACT = 3
} isc_intersect;

/** \brief Who draws the bounding surface and PARC's faces
 *         (ISC_PARAM_POLY_BACKEND). Both give the same depth within the
 *         24-bit depth precision. */
typedef enum isc_poly_backend {
  /** The library's own rasterizer on the renderer's threads. */
  ISC_POLY_CPU = 0,
  /** OpenGL 1.x fixed function on an OSMesa context owned by the renderer,
   *  created on first use (and again at each new viewport size).
   *  ISC_ERROR_UNSUPPORTED when the library was built without OSMesa
   *  (isc_has_feature(ISC_FEATURE_OSMESA) tells). A frame leaves the
   *  calling thread's OSMesa binding as it found it: none, or the caller's
   *  own current OSMesa context. Mesa's own allocations while drawing are
   *  beyond the library's reach: where Mesa aborts on running out of
   *  memory, so does the process (the CPU backend reports
   *  ISC_ERROR_OUT_OF_MEMORY). */
  ISC_POLY_GL = 1
} isc_poly_backend;

/** \brief Whether the voxels are read from a bricked copy (ISC_PARAM_BRICK). */
typedef enum isc_brick_mode {
  /** The default: bricked for ISC_METHOD_MINMAX and ISC_METHOD_ISBS_FULL
   *  (since v0.4; before, isbs-full only), which it speeds up by 15 to 25%
   *  on CT, when the copy (as large as the voxels) fits the volume's
   *  ISC_LIMIT_MAX_MEMORY; otherwise, or for the other methods, the
   *  caller's layout. Set ISC_BRICK_OFF to keep memory to the min-max map. */
  ISC_BRICK_AUTO = 0,
  /** Never: always the caller's layout. */
  ISC_BRICK_OFF = 1,
  /** Always: the volume builds (once) and keeps a bricked copy, counted by
   *  isc_volume_memory_bytes(). */
  ISC_BRICK_ON = 2
} isc_brick_mode;

/**
 * \brief Renderer parameters. Explicit values, grouped by hundreds; never
 *        renumbered. Each says its type (int or float), default and bounds
 *        (also available from isc_param_bounds()).
 */
typedef enum isc_param {
  /* --- traversal, 100s --- */
  /** int isc_method; default ISC_METHOD_MINMAX. Bounds [0, 4]. */
  ISC_PARAM_METHOD = 100,
  /** int isc_intersect; default ISC_INTERSECT_EXACT since v0.4 (before:
   *  ISC_INTERSECT_LINEAR). `isocast study` measured the sampled modes
   *  missing 0.03% to 0.4% of the surface pixels on CT (grazing rays and
   *  features thinner than a step) even at a step of 1/4 voxel; exact
   *  misses none, at about twice linear's time at a step of one voxel
   *  (docs/results.md, "Speed against accuracy"). */
  ISC_PARAM_INTERSECT = 101,
  /** int, refinements of ISC_INTERSECT_SECANT; default 2, bounds [1, 16]. */
  ISC_PARAM_SECANT_STEPS = 102,
  /** float, sampling step in voxels; default 1, bounds [1/64, 16].
   *  Unused by ISC_INTERSECT_EXACT, which visits every cell. */
  ISC_PARAM_STEP = 103,
  /** int, finest min-max node size m (cells per side); default 4 since
   *  v0.4 (8 before: 4 renders the CT scenes of docs/results.md 6 to 26%
   *  faster in exact mode, for a map of about 2% of the voxel bytes for
   *  uint8 volumes and 3.6% for 16-bit and float ones, instead of 0.45%,
   *  built once per volume), bounds [2, 64]. Coarser levels use 2m,
   *  4m, ... */
  ISC_PARAM_MINMAX_NODE = 104,
  /** float, min-max apron beta of the finest level in voxels; 0 (default)
   *  means m/2. Bounds [0, 64]. Skipping stays conservative for any beta:
   *  the test step of each level is derived from it (docs/minmax.md). */
  ISC_PARAM_MINMAX_BETA = 105,
  /** int, worker threads; 0 (default) = all cores that the thread
   *  creating the renderer or setting this may run on (its CPU affinity
   *  on Linux, normally the process's); 1 = the calling thread only.
   *  Bounds [0, 256]. Between the stages of a frame and for up to 0.5 ms
   *  after it, workers (and the caller, waiting for them) spin rather
   *  than sleep, unless the count exceeds those cores (since v0.4). */
  ISC_PARAM_THREADS = 106,
  /** int isc_brick_mode; default ISC_BRICK_AUTO. Bounds [0, 2]. */
  ISC_PARAM_BRICK = 107,
  /** float, accumulated opacity at which a ray stops compositing further
   *  surfaces; default 0.95, bounds [0, 1] (0: the first visible surface
   *  only). Since v0.3. */
  ISC_PARAM_OPACITY_THRESHOLD = 108,

  /* --- bounding surface and PARC, 300s --- */
  /** int isc_poly_backend; default ISC_POLY_CPU (on llvmpipe the faster one,
   *  docs/results.md). Bounds [0, 1]. */
  ISC_PARAM_POLY_BACKEND = 300,
  /** int, bounding-surface block k: one rectangle per k x k pixels at
   *  their nearest depth; default 2, bounds [1, 16] (1 = per pixel). */
  ISC_PARAM_BSURF_BLOCK = 301,
  /** float, voxels each ray starts before the bounding surface, against
   *  features thinner than a pixel or a sampling step; default 4, bounds
   *  [0, 1024]. The defaults keep isbs-full within 0.05% of the pixels of
   *  minmax over 36 frames turned 5 degrees (docs/bsurf.md). */
  ISC_PARAM_BSURF_MARGIN = 302,
  /** float, degrees: a view rotated more than this from the previous frame
   *  is rendered as a full frame; default 30, bounds [0, 180]. */
  ISC_PARAM_BSURF_MAX_ANGLE = 303,
  /** int, PARC macrocell size in cells per side; default 4, bounds [2, 16]. */
  ISC_PARAM_PARC_CELL = 304,
  /** int, 0 or 1: whether ISC_METHOD_ISBS_FULL uses the bounding surface in
   *  views whose rays start inside the volume (clip planes, a clip box, or
   *  a near plane that cuts the volume's box). Default 0: such frames are
   *  rendered as ISC_METHOD_MINMAX frames (reported as full frames), the
   *  same image at its speed; there the surface costs more per pixel than
   *  it saves (1.2 to 2.0 times min-max's time on the CT scenes of
   *  docs/bsurf.md). ISC_METHOD_ISBS keeps its surface either way.
   *  Bounds [0, 1]. */
  ISC_PARAM_BSURF_CUT_VIEWS = 305,

  /* --- shading, 200s --- */
  /** float, ambient coefficient; default 0.15, bounds [0, 1]. */
  ISC_PARAM_AMBIENT = 200,
  /** float, diffuse coefficient; default 0.75, bounds [0, 1]. */
  ISC_PARAM_DIFFUSE = 201,
  /** float, specular coefficient; default 0.25, bounds [0, 1]. */
  ISC_PARAM_SPECULAR = 202,
  /** float, Blinn-Phong exponent; default 32, bounds [1, 1024]. */
  ISC_PARAM_SHININESS = 203,

  /* --- clipping, 400s (since v0.3) --- */
  /** int, 1 (default) shows caps where a clip cuts the solid, 0 leaves the
   *  cut open. Bounds [0, 1]. */
  ISC_PARAM_CAP = 400,
  /** float, the caps' grey map: window centre, in rescaled units (the
   *  isovalues' units); default 0, bounds [-1e30, 1e30]. */
  ISC_PARAM_CAP_LEVEL = 401,
  /** float, the window's width; values below centre - width/2 are black,
   *  above centre + width/2 white. 0 (default) maps the volume's whole
   *  value range instead. Bounds [0, 1e30]. */
  ISC_PARAM_CAP_WIDTH = 402
} isc_param;

/**
 * \brief Creates a renderer with a width x height viewport (each in
 *        [1, ISC_MAX_VIEWPORT]), a default camera looking down -z at the
 *        origin, no isosurface, a transparent black background and the
 *        defaults of every ::isc_param.
 *        Its worker threads (ISC_PARAM_THREADS) are started here. The
 *        caller owns the handle: isc_renderer_destroy().
 * \return the handle or NULL; then isc_last_status() is
 *   ISC_ERROR_INVALID_ARGUMENT or ISC_ERROR_OUT_OF_MEMORY. Thread-safe.
 *   Since v0.1.
 */
ISC_API isc_renderer *isc_renderer_create(uint32_t width, uint32_t height);

/** \brief Destroys a renderer and joins its threads. NULL: no-op. Since v0.1. */
ISC_API void isc_renderer_destroy(isc_renderer *renderer);

/**
 * \brief Resizes the viewport (each side in [1, ISC_MAX_VIEWPORT]). The
 *        per-row spans are reallocated here; the buffers a method keeps per
 *        pixel (the saved frame, the polygon pass's depth, the host depth
 *        pick uses) by the next render that needs them. A new size drops
 *        the host depth isc_renderer_pick() would use. Renderer calls
 *        follow the thread rules above (one thread at a time).
 * \return ISC_ERROR_INVALID_ARGUMENT (NULL renderer, a side out of range),
 *   ISC_ERROR_OUT_OF_MEMORY; either way the viewport is unchanged.
 *   Since v0.1.
 */
ISC_API isc_status isc_renderer_set_viewport(isc_renderer *renderer,
                                             uint32_t width, uint32_t height);

/**
 * \brief Sets the camera (copied). Matrices must be finite and view*projection
 *        invertible. \return ISC_ERROR_INVALID_ARGUMENT (NULL renderer or
 *        camera, or bad matrices; the camera is unchanged).
 *        Since v0.1.
 */
ISC_API isc_status isc_renderer_set_camera(isc_renderer *renderer,
                                           const isc_camera *camera);

/** \brief One isosurface: value in rescaled units, straight RGBA in [0,1]. */
typedef struct isc_isosurface {
  float value;
  float rgba[4];
} isc_isosurface;

/**
 * \brief Sets the isosurfaces (copied). count in [0, ISC_MAX_ISOSURFACES];
 *        values and colours finite, colours in [0,1]; surfaces may be NULL
 *        when count is 0.
 *
 * The renderer sorts them by value (a stable sort: the given order need
 * not be sorted); of surfaces with equal values only the first given is
 * rendered (values are equal when they are once converted to stored units
 * and rounded to float). ISC_INTERSECT_EXACT compares the field with each
 * value converted in double, unrounded (since v0.4); the sampled modes,
 * whose samples are floats, with the float. A ray's level is the interval between consecutive values its
 * field lies in; every change of level along the ray is a crossing of the
 * surfaces between, shaded with their colours and composited front to back
 * (alpha is opacity) until the ray leaves the volume or its opacity reaches
 * ISC_PARAM_OPACITY_THRESHOLD. Two crossings within one step or cell are
 * two crossings: ISC_INTERSECT_EXACT finds both; the sampled modes find
 * those whose samples straddle each value. Surfaces of opacity 0 are
 * crossed but neither shaded nor written to depth: the depth output is
 * that of the first crossing with non-zero opacity.
 * \return ISC_ERROR_INVALID_ARGUMENT (NULL renderer, NULL surfaces with a
 *   count, too many, or a bad value or colour; the renderer keeps its
 *   surfaces). Since v0.1; several surfaces since v0.3.
 */
ISC_API isc_status isc_renderer_set_isosurfaces(isc_renderer *renderer,
                                                const isc_isosurface *surfaces,
                                                uint32_t count);

/**
 * \brief Sets the background (straight RGBA in [0,1], default 0,0,0,0;
 *        copied).
 * \return ISC_ERROR_INVALID_ARGUMENT (NULL renderer or rgba, a channel
 *   outside [0,1] or NaN; the background is unchanged). Since v0.1.
 */
ISC_API isc_status isc_renderer_set_background(isc_renderer *renderer,
                                               const float rgba[4]);

/**
 * \brief Sets the clip planes (copied): up to ISC_MAX_CLIP_PLANES world-space
 *        half-spaces, planes[4i..4i+3] = (a, b, c, d) keeping the points p
 *        where a p.x + b p.y + c p.z + d >= 0 (glClipPlane's rule). Each
 *        must be finite with (a, b, c) non-zero. count 0 (planes may then
 *        be NULL) removes them. Surfaces are cut; where a ray enters the
 *        solid (its field at or past the first isovalue) at a clip plane, a
 *        cap shows the field through the ISC_PARAM_CAP_LEVEL/WIDTH grey
 *        map, with the opacity of the surface whose solid it enters.
 *        Changing the clip state makes the next ISC_METHOD_ISBS* frame a
 *        full frame.
 * \return ISC_ERROR_INVALID_ARGUMENT (NULL renderer, planes NULL with
 *   count > 0, count too large, a non-finite or zero-normal plane, or one
 *   whose d is so large against (a, b, c) that it lies at infinity; the
 *   renderer keeps its planes). Since v0.3.
 */
ISC_API isc_status isc_renderer_set_clip_planes(isc_renderer *renderer,
                                                const double *planes,
                                                uint32_t count);

/** \brief isc_clip_box.mode. */
typedef enum isc_clip_box_mode {
  /** No clip box (default). */
  ISC_CLIP_BOX_OFF = 0,
  /** Keep what lies inside the box. */
  ISC_CLIP_BOX_INSIDE = 1,
  /** Keep what lies outside the box (cut a window into the volume). */
  ISC_CLIP_BOX_OUTSIDE = 2
} isc_clip_box_mode;

/**
 * \brief A clip box: [lo, hi] in box coordinates, placed in the world by
 *        box_to_world (an affine, invertible, column-major 4x4; identity
 *        for a box aligned with the world axes, a rotation for an oriented
 *        one). Fill with isc_clip_box_init() first.
 */
typedef struct isc_clip_box {
  /** sizeof(isc_clip_box), set by isc_clip_box_init(). */
  uint32_t struct_size;
  /** isc_clip_box_mode; default ISC_CLIP_BOX_OFF. */
  int32_t mode;
  /** Corners in box coordinates, lo[i] <= hi[i], finite. */
  double lo[3], hi[3];
  /** Box to world; default identity. */
  double box_to_world[16];
} isc_clip_box;

/** \brief Fills *box with defaults (off, empty, identity). NULL: no-op.
 *         Since v0.3. */
ISC_API void isc_clip_box_init(isc_clip_box *box);

/**
 * \brief Sets the clip box (copied); NULL or mode ISC_CLIP_BOX_OFF removes
 *        it. It cuts and caps as the clip planes do, and applies with them
 *        (what is kept must be kept by every plane and by the box).
 * \return ISC_ERROR_INVALID_ARGUMENT (NULL renderer, bad struct_size or
 *   mode, lo > hi or non-finite, a box_to_world that is not finite, affine
 *   and invertible; the renderer keeps its box). Since v0.3.
 */
ISC_API isc_status isc_renderer_set_clip_box(isc_renderer *renderer,
                                             const isc_clip_box *box);

/**
 * \brief Sets an integer parameter.
 * \return ISC_ERROR_INVALID_ARGUMENT for a NULL renderer, an unknown or
 *   float parameter, or a value out of bounds (the renderer keeps its old
 *   value); ISC_ERROR_UNSUPPORTED for ISC_POLY_GL in a build without
 *   OSMesa;
 *   ISC_ERROR_OUT_OF_MEMORY if worker threads cannot be started (the
 *   renderer keeps the threads it had). Since v0.1.
 */
ISC_API isc_status isc_renderer_set_int(isc_renderer *renderer,
                                        isc_param param, int32_t value);

/**
 * \brief Sets a float parameter.
 * \return ISC_ERROR_INVALID_ARGUMENT for a NULL renderer, an unknown or
 *   integer parameter, or a value out of bounds or not finite. Since v0.1.
 */
ISC_API isc_status isc_renderer_set_float(isc_renderer *renderer,
                                          isc_param param, float value);

/** \brief Reads an integer parameter into *value.
 *  \return ISC_ERROR_INVALID_ARGUMENT for a NULL renderer or value, or an
 *    unknown or float parameter (*value is not written). Since v0.1. */
ISC_API isc_status isc_renderer_get_int(const isc_renderer *renderer,
                                        isc_param param, int32_t *value);

/** \brief Reads a float parameter into *value.
 *  \return ISC_ERROR_INVALID_ARGUMENT for a NULL renderer or value, or an
 *    unknown or integer parameter (*value is not written). Since v0.1. */
ISC_API isc_status isc_renderer_get_float(const isc_renderer *renderer,
                                          isc_param param, float *value);

/**
 * \brief The bounds and default of any parameter (int ones as doubles);
 *        is_float tells its type. Any output pointer may be NULL.
 * \return ISC_ERROR_INVALID_ARGUMENT for an unknown parameter. Thread-safe.
 *   Since v0.1.
 */
ISC_API isc_status isc_param_bounds(isc_param param, double *min_value,
                                    double *max_value, double *default_value,
                                    int *is_float);

/**
 * \brief The message of the renderer's last error ("" if none). Owned by the
 *        renderer, valid until its next failing call: read it on the
 *        thread driving the renderer. NULL gives "". Since v0.1.
 */
ISC_API const char *isc_renderer_error_message(const isc_renderer *renderer);

/**
 * \brief Heap bytes the library holds for this renderer: the handle and
 *        every buffer it owns, vectors counted by their capacity.
 *
 * Counted: the saved frame's depth and pixel kinds (two of them), the
 * entry levels of frames whose rays enter inside the volume, and the
 * bounding surface's block grid (ISC_METHOD_ISBS*); the polygon pass's
 * nearest and farthest depth buffers (one per raster thread) and its
 * scratch; PARC's macrocell ranges and faces, which
 * the renderer keeps for the last volume it drew with ISC_METHOD_PARC;
 * the copy of the host depth kept for isc_renderer_pick(); per-row and
 * per-thread scratch; and, with ISC_POLY_GL, the colour buffer and vertex
 * batch the library allocates and hands to OpenGL. Not counted: the
 * volume's structures (isc_volume_memory_bytes() counts those), memory
 * that Mesa allocates inside its context (e.g. its depth buffer), and the
 * worker threads' stacks.
 *
 * Most buffers are allocated by the first frame of a viewport with a
 * given method, so the figure grows then; later frames of the same
 * viewport and method leave it unchanged (they allocate nothing, see
 * isc_renderer_render()). A smaller viewport does not release every
 * buffer (some keep the capacity of a larger viewport they served), so
 * the figure may stay above that of a renderer created at the smaller
 * size; isc_renderer_destroy() releases everything.
 * \return the byte count, or 0 for a NULL renderer. Never fails. Same
 *   thread rules as the other calls on a renderer: it must not run
 *   concurrently with a render, pick or setter on the same renderer;
 *   different renderers may be queried concurrently. Since v0.4.
 */
ISC_API uint64_t isc_renderer_memory_bytes(const isc_renderer *renderer);

/* ======================================================================== */
/*  Rendering                                                               */
/* ======================================================================== */

/** \brief Depth conventions (isc_frame_buffers.depth_mode). */
typedef enum isc_depth_mode {
  /** GL window z in [0,1] under the camera's projection; 1 = no surface. */
  ISC_DEPTH_WINDOW_Z = 0,
  /** Linear eye depth -z_eye in world units; +inf = no surface. */
  ISC_DEPTH_EYE = 1
} isc_depth_mode;

/** \brief isc_frame_buffers.flags bits. */
typedef enum isc_frame_flags {
  /** Row 0 of the outputs is the bottom row (glReadPixels order). */
  ISC_FRAME_BOTTOM_UP = 1u << 0
} isc_frame_flags;

/**
 * \brief Caller-owned outputs of one render. Fill with
 *        isc_frame_buffers_init() first. Both outputs are optional.
 */
typedef struct isc_frame_buffers {
  /** sizeof(isc_frame_buffers), set by isc_frame_buffers_init(), or the
   *  shorter v0.2 size (no host depth: see below); any other value is
   *  INVALID_ARGUMENT. */
  uint32_t struct_size;
  /** width*height RGBA8 pixels or NULL; rows rgba_pitch bytes apart. A
   *  pitch is ignored when its buffer is NULL. */
  uint8_t *rgba;
  /** Bytes between rows, >= 4*width. */
  size_t rgba_pitch;
  /** width*height floats or NULL; rows depth_pitch bytes apart. */
  float *depth;
  /** Bytes between rows, >= 4*width. */
  size_t depth_pitch;
  /** isc_depth_mode; default ISC_DEPTH_WINDOW_Z. */
  int32_t depth_mode;
  /** ISC_FRAME_* bits; default 0 (top-down). Unknown bits are
   *  INVALID_ARGUMENT. */
  uint32_t flags;
  /* --- since v0.3 (a caller built against v0.2 passes the shorter
   *     struct_size and has none) --- */
  /** The host's depth buffer, width*height floats or NULL (default): each
   *  ray ends at the host's opaque geometry there, and the depth output is
   *  the nearer of the two. Read only; rows host_depth_pitch bytes apart,
   *  in the order the flags give the outputs. Values in host_depth_mode's
   *  convention under this frame's camera; a NaN is no geometry, and so is
   *  an eye depth at or behind a perspective eye. Window z outside [0, 1]
   *  is clamped to it. */
  const float *host_depth;
  /** Bytes between rows, >= 4*width (when host_depth is set). */
  size_t host_depth_pitch;
  /** isc_depth_mode of host_depth; default ISC_DEPTH_WINDOW_Z. */
  int32_t host_depth_mode;
} isc_frame_buffers;

/** \brief Fills *fb with defaults (no outputs, no host depth). NULL: no-op.
 *         Since v0.1. */
ISC_API void isc_frame_buffers_init(isc_frame_buffers *fb);

/**
 * \brief What one frame cost. Fill with isc_frame_stats_init() first (or
 *        set struct_size); the library writes only the first struct_size
 *        bytes, so a caller built against an older, shorter struct is safe.
 *        Times in milliseconds, in the terms of the paper's Table 1.
 */
typedef struct isc_frame_stats {
  uint32_t struct_size;
  /** Bounding-surface generation (0 for brute and minmax). */
  double ms_surface;
  /** Polygon rendering: GL draw + read-back (0 for brute and minmax). */
  double ms_polygon;
  /** Ray casting, including shading. */
  double ms_raycast;
  /** The whole render call, including building lazily built structures. */
  double ms_total;
  /** Rays traced (pixels whose ray met the volume box; with the min-max
   *  map, minmax and isbs-full also leave out rays that miss every node
   *  holding an isovalue). */
  uint64_t rays_cast;
  /** Pixels not traced (ray missing the box or every node holding an
   *  isovalue, or ruled out by the polygon pass). */
  uint64_t rays_ruled_out;
  /** Rays that hit a surface. */
  uint64_t rays_hit;
  /** Field samples taken by the sampled modes (trilinear evaluations). */
  uint64_t samples;
  /** Cells tested for a root by ISC_INTERSECT_EXACT. */
  uint64_t cells_tested;
  /** Min-max node tests that skipped a segment. */
  uint64_t nodes_skipped;
  /** Min-max node tests that failed and descended a level. */
  uint64_t nodes_descended;
  /** Polygons drawn (0 for brute and minmax). */
  uint64_t polygons;
  /** 1 if the frame was rendered without reuse of a previous frame. */
  uint32_t full_frame;
  /** Worker threads that took part (including the caller's). */
  uint32_t threads;
} isc_frame_stats;

/** \brief Fills *stats with zeros and sets struct_size. NULL: no-op.
 *         Since v0.1. */
ISC_API void isc_frame_stats_init(isc_frame_stats *stats);

/**
 * \brief Renders volume with the renderer's state into the caller's buffers.
 * \param fb outputs (copied at entry; none written on failure).
 * \param stats NULL or filled on success.
 * \return ISC_ERROR_INVALID_ARGUMENT (NULL renderer, volume or fb, bad
 *   fb or stats struct_size, pitch too small, misaligned depth buffer,
 *   unknown depth mode or flags),
 *   ISC_ERROR_INVALID_OPERATION (no isosurface set),
 *   ISC_ERROR_LIMIT (the min-max map, or the bricked copy ISC_BRICK_ON
 *   asks for, that this frame needs would pass the volume's
 *   ISC_LIMIT_MAX_MEMORY, with what builds running at once on other
 *   threads need; since v0.2; or PARC's macrocell ranges and faces
 *   would, since v0.4),
 *   ISC_ERROR_OUT_OF_MEMORY (building the min-max map, the bricked copy or
 *   PARC's macrocells on first use, or the per-pixel buffers of the first
 *   frame of a viewport with a method or host depth),
 *   ISC_ERROR_UNSUPPORTED (ISC_POLY_GL and OSMesa cannot make a context).
 * Nothing the caller owns is written on failure, and a renderer's saved
 * frame (ISC_METHOD_ISBS*) is kept. A structure the failed render had
 * already built for the volume (its min-max map) is kept too: the volume's
 * structures are caches shared by its renderers.
 * After the first frame of a viewport with a given method (for PARC: and
 * isovalue and macrocell size; for ISC_METHOD_ISBS*: and the first whose
 * rays enter inside the volume, at clip planes or a clip box or at a near
 * plane cutting it, which saves their entry levels), a render with the CPU
 * polygon backend performs no heap allocation (OSMesa allocates inside
 * Mesa).
 * The volume may be shared; the renderer must not be used concurrently.
 * Since v0.1.
 */
ISC_API isc_status isc_renderer_render(isc_renderer *renderer,
                                       const isc_volume *volume,
                                       const isc_frame_buffers *fb,
                                       isc_frame_stats *stats);

/**
 * \brief What lies under one pixel (isc_renderer_pick). Fill with
 *        isc_pick_result_init() first (or set struct_size); the library
 *        writes only the first struct_size bytes.
 */
typedef struct isc_pick_result {
  uint32_t struct_size;
  /** 1 if a visible surface or cap lies under the pixel, else 0 (and the
   *  other fields are zero). */
  int32_t hit;
  /** Index of the surface in the array last given to
   *  isc_renderer_set_isosurfaces; for a cap, the surface whose solid the
   *  cap cuts. */
  int32_t surface;
  /** 1 if the hit is a cap (a clip plane or box face), else 0. */
  int32_t cap;
  /** World position of the hit. */
  double position[3];
  /** World unit normal, facing the eye (the gradient's direction, or the
   *  clip face's for a cap). */
  double normal[3];
  /** The field there, in rescaled units. */
  double value;
  /** World distance from the ray's origin (the eye for a perspective
   *  camera, the near plane for an orthographic one). */
  double t;
  /** Linear eye depth (-z_eye, world units), as ISC_DEPTH_EYE writes it. */
  double depth;
} isc_pick_result;

/** \brief Fills *result with zeros and sets struct_size. NULL: no-op.
 *         Since v0.3. */
ISC_API void isc_pick_result_init(isc_pick_result *result);

/**
 * \brief The first visible surface under pixel (x, y) (x from the left,
 *        y from the top) with the renderer's current state: the surface
 *        (or cap) whose colour and depth a render shows first there, with
 *        clipping, and with the host depth of the renderer's last
 *        successful render when it had one. Traces one ray as
 *        ISC_METHOD_MINMAX does (every method shows the same surfaces but
 *        the ISBS ones, which may on rare pixels show one later).
 * \return ISC_ERROR_INVALID_ARGUMENT (NULL renderer, volume or result, a
 *   struct_size below 8, x or y outside the viewport),
 *   ISC_ERROR_INVALID_OPERATION (no isosurface set), the render's
 *   ISC_ERROR_LIMIT and ISC_ERROR_OUT_OF_MEMORY (building the min-max
 *   map). *result is written only on success. Same thread rules as
 *   isc_renderer_render. Since v0.3.
 */
ISC_API isc_status isc_renderer_pick(isc_renderer *renderer,
                                     const isc_volume *volume, uint32_t x,
                                     uint32_t y, isc_pick_result *result);

#ifdef __cplusplus
}
#endif

#endif /* ISOCAST_H */
