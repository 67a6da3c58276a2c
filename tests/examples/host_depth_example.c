/* host_depth_example.c: an isosurface from isocast composited with a host
 * program's own OpenGL geometry, through the host's depth buffer.
 *
 * The "host" draws two opaque quads with fixed-function OpenGL 1.x on an
 * OSMesa context (24-bit depth): a red one in front of a sphere's surface
 * and a blue one behind it. It reads back its colour and its depth buffer
 * (window z in [0,1], bottom-up rows, as glReadPixels gives them), hands
 * the depth to isocast with the same camera matrices, so each ray ends at
 * the host's geometry, and blends the two images by depth.
 *
 *   host_depth_example [OUT.ppm]          writes the composite (default
 *                                         host_depth_example.ppm)
 *   host_depth_example --check [OUT.ppm]  also checks the occlusion both ways;
 *                                         exit status 1 if a check fails
 *
 * C99; only isocast.h and OSMesa/GL 1.x. See docs/examples.md.
 */
#include <GL/gl.h>
#include <GL/osmesa.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "isocast.h"

enum { N = 32, W = 160, H = 120 };

/* The sphere: voxel value 200 - 10 * (distance to the centre), so the
 * isosurface 100 is a sphere of radius 10 voxels. One world unit per voxel. */
static const double kCentre[3] = {15.5, 15.5, 15.5};
static const float kIso = 100.0f;
/* The host's quads, facing the eye (which looks down -z): z and x, y ranges.
 * The red one lies in front of the sphere (whose front is at z 25.5), the
 * blue one behind it (its back is at z 5.5); both reach out of the volume's
 * box [0,31]^3, so some of their pixels see no voxel at all. */
static const double kFrontZ = 28.0, kFrontX[2] = {-4.0, 13.0};
static const double kBackZ = 3.0, kBackX[2] = {18.0, 36.0};
static const double kQuadY[2] = {2.0, 29.0};
static const GLfloat kClear[4] = {0.1f, 0.1f, 0.15f, 1.0f};

typedef struct Image {
  uint8_t rgba[W * H * 4]; /* rows bottom-up */
  float depth[W * H];      /* window z; 1 = nothing */
} Image;

static int fail(const char *what, isc_status st, const isc_renderer *r) {
  fprintf(stderr, "host_depth_example: %s: %s: %s\n", what, isc_status_string(st),
          r ? isc_renderer_error_message(r) : isc_last_error_message());
  return 1;
}

static void make_sphere(uint8_t *v) {
  int i, j, k;
  for (k = 0; k < N; ++k)
    for (j = 0; j < N; ++j)
      for (i = 0; i < N; ++i) {
        double dx = i - kCentre[0], dy = j - kCentre[1], dz = k - kCentre[2];
        double f = 200.0 - 10.0 * sqrt(dx * dx + dy * dy + dz * dz);
        v[(k * N + j) * N + i] = (uint8_t)(f < 0 ? 0 : f + 0.5);
      }
}

static void quad(double x0, double x1, double z) {
  glVertex3d(x0, kQuadY[0], z);
  glVertex3d(x1, kQuadY[0], z);
  glVertex3d(x1, kQuadY[1], z);
  glVertex3d(x0, kQuadY[1], z);
}

/* The host's frame: its own geometry under the shared camera. */
static int draw_host(const isc_camera *cam, Image *host) {
  glViewport(0, 0, W, H);
  glClearColor(kClear[0], kClear[1], kClear[2], kClear[3]);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glMatrixMode(GL_PROJECTION);
  glLoadMatrixd(cam->projection); /* column-major, as OpenGL wants it */
  glMatrixMode(GL_MODELVIEW);
  glLoadMatrixd(cam->view);
  glBegin(GL_QUADS);
  glColor3f(0.9f, 0.1f, 0.1f);
  quad(kFrontX[0], kFrontX[1], kFrontZ);
  glColor3f(0.1f, 0.2f, 0.9f);
  quad(kBackX[0], kBackX[1], kBackZ);
  glEnd();
  glFinish();
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, host->rgba);
  glReadPixels(0, 0, W, H, GL_DEPTH_COMPONENT, GL_FLOAT, host->depth);
  if (glGetError() != GL_NO_ERROR) {
    fprintf(stderr, "host_depth_example: OpenGL reported an error\n");
    return 1;
  }
  return 0;
}

/* isocast's frame: rays end at the host's depth; rows bottom-up to match. */
static int render_volume(const isc_camera *cam, const Image *host, Image *iso) {
  static uint8_t voxels[N * N * N];
  const isc_isosurface sphere = {kIso, {0.8f, 0.8f, 0.75f, 1.0f}};
  const float transparent[4] = {0, 0, 0, 0};
  isc_volume_desc vd;
  isc_volume *vol;
  isc_renderer *r;
  isc_frame_buffers fb;
  isc_status st;

  make_sphere(voxels);
  isc_volume_desc_init(&vd);
  vd.type = ISC_VOXEL_UINT8;
  vd.data = voxels; /* zero-copy: static, outlives the volume */
  vd.data_bytes = sizeof voxels;
  vd.dims[0] = vd.dims[1] = vd.dims[2] = N;
  vol = isc_volume_create(&vd);
  if (!vol) return fail("isc_volume_create", isc_last_status(), NULL);
  r = isc_renderer_create(W, H);
  if (!r) {
    isc_volume_destroy(vol);
    return fail("isc_renderer_create", isc_last_status(), NULL);
  }

  isc_frame_buffers_init(&fb);
  fb.rgba = iso->rgba;
  fb.rgba_pitch = W * 4;
  fb.depth = iso->depth;
  fb.depth_pitch = W * sizeof(float);
  fb.depth_mode = ISC_DEPTH_WINDOW_Z;
  fb.flags = ISC_FRAME_BOTTOM_UP; /* glReadPixels' row order */
  fb.host_depth = host->depth;
  fb.host_depth_pitch = W * sizeof(float);
  fb.host_depth_mode = ISC_DEPTH_WINDOW_Z;

  st = isc_renderer_set_camera(r, cam);
  if (st == ISC_OK) st = isc_renderer_set_isosurfaces(r, &sphere, 1);
  if (st == ISC_OK) st = isc_renderer_set_background(r, transparent);
  if (st == ISC_OK) st = isc_renderer_set_int(r, ISC_PARAM_THREADS, 1);
  if (st == ISC_OK) st = isc_renderer_render(r, vol, &fb, NULL);
  if (st != ISC_OK) fail("render", st, r);
  isc_renderer_destroy(r);
  isc_volume_destroy(vol);
  return st != ISC_OK;
}

/* isocast's straight-alpha pixel over the host's where it is nearer. */
static void composite(const Image *host, const Image *iso, Image *out) {
  int p, c;
  for (p = 0; p < W * H; ++p) {
    const uint8_t *s = iso->rgba + 4 * p, *d = host->rgba + 4 * p;
    uint8_t *o = out->rgba + 4 * p;
    if (s[3] > 0 && iso->depth[p] <= host->depth[p]) {
      double a = s[3] / 255.0;
      for (c = 0; c < 3; ++c) o[c] = (uint8_t)(a * s[c] + (1.0 - a) * d[c] + 0.5);
      o[3] = (uint8_t)(s[3] + (1.0 - a) * d[3] + 0.5);
    } else {
      memcpy(o, d, 4);
    }
    out->depth[p] = iso->depth[p] < host->depth[p] ? iso->depth[p] : host->depth[p];
  }
}

static int write_ppm(const char *path, const Image *img) {
  int y, x;
  FILE *f = fopen(path, "wb");
  if (!f) {
    fprintf(stderr, "host_depth_example: cannot write %s\n", path);
    return 1;
  }
  fprintf(f, "P6\n%d %d\n255\n", W, H);
  for (y = H - 1; y >= 0; --y) /* PPM rows go top-down */
    for (x = 0; x < W; ++x) fwrite(img->rgba + 4 * (y * W + x), 1, 3, f);
  if (fclose(f) != 0) {
    fprintf(stderr, "host_depth_example: cannot write %s\n", path);
    return 1;
  }
  printf("wrote %s (%dx%d)\n", path, W, H);
  return 0;
}

/* ---- check mode ---------------------------------------------------------- */

static int failures = 0;

static void expect(int ok, const char *what, int px, int py, const char *detail) {
  printf("%s %s at pixel %d,%d (from the bottom left)%s%s\n", ok ? "ok  " : "FAIL", what, px, py,
         detail[0] ? ": " : "", detail);
  if (!ok) ++failures;
}

/* The pixel whose centre sees world point p (bottom-up rows). */
static int project(const isc_camera *cam, const double p[3], int *px, int *py) {
  double eye[4], clip[4];
  int i, k;
  for (i = 0; i < 4; ++i) {
    eye[i] = cam->view[12 + i];
    for (k = 0; k < 3; ++k) eye[i] += cam->view[4 * k + i] * p[k];
  }
  for (i = 0; i < 4; ++i) {
    clip[i] = 0;
    for (k = 0; k < 4; ++k) clip[i] += cam->projection[4 * k + i] * eye[k];
  }
  if (!(clip[3] > 0)) return 0;
  *px = (int)floor((clip[0] / clip[3] + 1.0) * 0.5 * W);
  *py = (int)floor((clip[1] / clip[3] + 1.0) * 0.5 * H);
  return *px >= 0 && *px < W && *py >= 0 && *py < H;
}

static int same_rgba(const uint8_t *a, const uint8_t *b) { return memcmp(a, b, 4) == 0; }

/* Eye rays may end at the host's depth a float rounding away from it. */
static int same_depth(float a, float b) { return fabsf(a - b) <= 1e-6f; }

enum Expect { SHOWS_FRONT_QUAD, SHOWS_SPHERE_OVER_BACK_QUAD, SHOWS_SPHERE, SHOWS_BACK_QUAD };

static void check_point(const isc_camera *cam, const Image *host, const Image *iso,
                        const Image *out, const double world[3], enum Expect want,
                        const char *what) {
  char detail[256];
  int px, py, p;
  if (!project(cam, world, &px, &py)) {
    expect(0, what, -1, -1, "the point is not in view");
    return;
  }
  p = py * W + px;
  snprintf(detail, sizeof detail,
           "host depth %.6f, isocast depth %.6f alpha %d, composite %d,%d,%d, host %d,%d,%d",
           host->depth[p], iso->depth[p], iso->rgba[4 * p + 3], out->rgba[4 * p],
           out->rgba[4 * p + 1], out->rgba[4 * p + 2], host->rgba[4 * p], host->rgba[4 * p + 1],
           host->rgba[4 * p + 2]);
  switch (want) {
    case SHOWS_FRONT_QUAD:
    case SHOWS_BACK_QUAD:
      /* The quad covers the sphere or there is none behind it: the ray
       * ended at the host's geometry, showing nothing, at the host's depth. */
      expect(host->depth[p] < 1.0f && iso->rgba[4 * p + 3] == 0 &&
                 same_depth(iso->depth[p], host->depth[p]) &&
                 same_rgba(out->rgba + 4 * p, host->rgba + 4 * p),
             what, px, py, detail);
      break;
    case SHOWS_SPHERE_OVER_BACK_QUAD:
    case SHOWS_SPHERE:
      /* The opaque sphere is nearer: the composite is isocast's pixel. */
      expect(iso->rgba[4 * p + 3] == 255 && iso->depth[p] < host->depth[p] &&
                 (want == SHOWS_SPHERE ? host->depth[p] == 1.0f : host->depth[p] < 1.0f) &&
                 same_rgba(out->rgba + 4 * p, iso->rgba + 4 * p) &&
                 !same_rgba(out->rgba + 4 * p, host->rgba + 4 * p),
             what, px, py, detail);
      break;
  }
}

static void check(const isc_camera *cam, const Image *host, const Image *iso, const Image *out) {
  /* Points on the quads; the eye's rays through them meet the sphere (or,
   * for the last, pass it by), well away from every edge. */
  const double front_over_sphere[3] = {9.0, 15.5, kFrontZ};
  const double back_under_sphere[3] = {22.0, 15.5, kBackZ};
  const double sphere_alone[3] = {15.5, 15.5, 25.5};
  const double back_alone[3] = {28.0, 27.0, kBackZ};
  const double front_off_box[3] = {-2.0, 15.5, kFrontZ}; /* its ray misses the box */
  const int corners[4][2] = {{1, 1}, {W - 2, 1}, {1, H - 2}, {W - 2, H - 2}};
  int p, i, nearer = 0, ended = 0;
  char detail[160];

  check_point(cam, host, iso, out, front_over_sphere, SHOWS_FRONT_QUAD,
              "the red quad in front hides the sphere");
  check_point(cam, host, iso, out, back_under_sphere, SHOWS_SPHERE_OVER_BACK_QUAD,
              "the sphere hides the blue quad behind it");
  check_point(cam, host, iso, out, sphere_alone, SHOWS_SPHERE, "the sphere alone");
  check_point(cam, host, iso, out, back_alone, SHOWS_BACK_QUAD, "the blue quad alone");
  check_point(cam, host, iso, out, front_off_box, SHOWS_FRONT_QUAD,
              "the red quad where the ray misses the volume's box");
  for (i = 0; i < 4; ++i) {
    const uint8_t *o;
    p = corners[i][1] * W + corners[i][0];
    o = out->rgba + 4 * p;
    snprintf(detail, sizeof detail, "composite %d,%d,%d,%d, depths %.6f %.6f", o[0], o[1], o[2],
             o[3], host->depth[p], iso->depth[p]);
    expect(iso->rgba[4 * p + 3] == 0 && iso->depth[p] == 1.0f && host->depth[p] == 1.0f &&
               same_rgba(o, host->rgba + 4 * p),
           "neither: the background", corners[i][0], corners[i][1], detail);
  }
  /* Every pixel: isocast's depth is the nearer of its surface and the host's
   * geometry, so never beyond the host's, and equal to it where it shows
   * nothing. */
  for (p = 0; p < W * H; ++p) {
    if (iso->depth[p] > host->depth[p] + 1e-6f) ++nearer;
    if (iso->rgba[4 * p + 3] == 0 && !same_depth(iso->depth[p], host->depth[p])) ++ended;
  }
  snprintf(detail, sizeof detail, "%d pixels deeper than the host's depth, %d empty pixels whose "
           "depth is not the host's", nearer, ended);
  expect(nearer == 0 && ended == 0, "isocast's depth is the nearer of the two everywhere", 0, 0,
         detail);
}

int main(int argc, char **argv) {
  static Image host, iso, out;
  const double eye[3] = {kCentre[0], kCentre[1], kCentre[2] + 70.0};
  const double up[3] = {0.0, 1.0, 0.0};
  const char *path = NULL;
  int check_mode = 0, i, rc = 0;
  isc_camera cam;
  isc_status st;
  OSMesaContext ctx;
  static GLubyte gl_buffer[W * H * 4];

  for (i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--check") == 0) check_mode = 1;
    else if (argv[i][0] == '-' || path) {
      fprintf(stderr, "usage: %s [--check] [OUT.ppm]\n", argv[0]);
      return 2;
    } else path = argv[i];
  }
  if (!path && !check_mode) path = "host_depth_example.ppm";
  if (isc_version_number() / 10000 != ISC_VERSION_MAJOR) {
    fprintf(stderr, "libisocast %s does not match header %s\n", isc_version_string(),
            ISC_VERSION_STRING);
    return 1;
  }

  /* One camera for both: the host loads its matrices into OpenGL. */
  st = isc_camera_look_at(&cam, eye, kCentre, up, 30.0, (double)W / H, 40.0, 110.0);
  if (st != ISC_OK) return fail("isc_camera_look_at", st, NULL);

  /* RGBA with a 24-bit depth buffer, no stencil or accumulation. */
  ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
  if (!ctx || !OSMesaMakeCurrent(ctx, gl_buffer, GL_UNSIGNED_BYTE, W, H)) {
    fprintf(stderr, "host_depth_example: cannot make an OSMesa context\n");
    if (ctx) OSMesaDestroyContext(ctx);
    return 1;
  }
  rc = draw_host(&cam, &host);
  OSMesaDestroyContext(ctx);
  if (rc) return rc;

  if (render_volume(&cam, &host, &iso)) return 1;
  composite(&host, &iso, &out);
  if (path && write_ppm(path, &out)) return 1;
  if (check_mode) {
    check(&cam, &host, &iso, &out);
    printf("%s: %d check%s failed\n", failures ? "FAIL" : "ok", failures, failures == 1 ? "" : "s");
    return failures ? 1 : 0;
  }
  return 0;
}
