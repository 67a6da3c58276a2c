/* ab_frames: one side of an A/B frame-time comparison of two builds of
 * libisocast (run by tests/bench/ab_frames.py, which says why).
 *
 *   ab_frames IN_FD OUT_FD VOLUME X Y Z TYPE ISO METHOD THREADS FRAMES SIZE
 *             [i:PARAM=VALUE | f:PARAM=VALUE | turn=DEG ...]
 *
 * Renders a turntable (azimuth 30 + 5 degrees per frame, elevation 20,
 * 30-degree perspective, linear intersection) of VOLUME (.raw or .raw.gz)
 * at ISO (V, or V1+V2+...: all but the last at 30% opacity), SIZE x SIZE
 * pixels: a warm-up frame, then FRAMES frames.
 * Before each frame it waits for a byte on IN_FD and after it writes one to
 * OUT_FD, so that two such processes render in turn. Prints each counted
 * frame's milliseconds, one per line. turn= changes the 5 degrees per
 * frame. i:/f: set an int or float renderer
 * parameter by its ISC_PARAM_* number after the defaults above. Only the
 * public C API. */
#include <isocast.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <zlib.h>

static double now_ms(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

static int fail(const char* what) {
  fprintf(stderr, "ab_frames: %s\n", what);
  return 2;
}

int main(int argc, char** argv) {
  if (argc < 13)
    return fail("usage: IN_FD OUT_FD VOLUME X Y Z TYPE ISO METHOD THREADS FRAMES SIZE [i:P=V|f:P=V ...]");
  const int in = atoi(argv[1]), out = atoi(argv[2]);
  signal(SIGPIPE, SIG_IGN);
  const uint64_t dims[3] = {strtoull(argv[4], 0, 10), strtoull(argv[5], 0, 10), strtoull(argv[6], 0, 10)};
  const char* type = argv[7];
  /* ISO: one value, or several joined by '+' (all but the last at 30%
     opacity, as bench --table1's skin+bone). */
  isc_isosurface surf[8];
  uint32_t nsurf = 0;
  for (const char* q = argv[8]; *q && nsurf < 8;) {
    char* end;
    surf[nsurf].value = strtof(q, &end);
    if (end == q) return fail("bad ISO");
    surf[nsurf].rgba[0] = 1.0f, surf[nsurf].rgba[1] = 0.94f, surf[nsurf].rgba[2] = 0.86f;
    surf[nsurf].rgba[3] = 0.3f;
    ++nsurf;
    q = *end == '+' ? end + 1 : end;
    if (*end && *end != '+') return fail("bad ISO");
  }
  if (nsurf == 0) return fail("bad ISO");
  surf[nsurf - 1].rgba[3] = 1.0f;
  const int method = atoi(argv[9]), threads = atoi(argv[10]), frames = atoi(argv[11]);
  const int size = atoi(argv[12]);
  isc_voxel_type vt;
  size_t bytes;
  if (!strcmp(type, "uint8")) vt = ISC_VOXEL_UINT8, bytes = 1;
  else if (!strcmp(type, "int16")) vt = ISC_VOXEL_INT16, bytes = 2;
  else if (!strcmp(type, "uint16")) vt = ISC_VOXEL_UINT16, bytes = 2;
  else if (!strcmp(type, "float32")) vt = ISC_VOXEL_FLOAT32, bytes = 4;
  else return fail("TYPE is uint8, int16, uint16 or float32");
  if (frames < 1 || size < 1 || !dims[0] || !dims[1] || !dims[2]) return fail("bad numbers");
  const uint64_t n = dims[0] * dims[1] * dims[2] * bytes;
  unsigned char* vox = malloc(n);
  gzFile f = gzopen(argv[3], "rb");  /* reads plain files too */
  if (!vox || !f) return fail("cannot open the volume");
  for (uint64_t got = 0; got < n;) {
    const unsigned chunk = (unsigned)(n - got < (1u << 30) ? n - got : (1u << 30));
    const int r = gzread(f, vox + got, chunk);
    if (r <= 0) return fail("short volume file");
    got += (uint64_t)r;
  }
  gzclose(f);
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  d.type = vt;
  d.data = vox;
  d.data_bytes = n;
  memcpy(d.dims, dims, sizeof dims);
  isc_volume* v = isc_volume_create(&d);
  isc_renderer* r = isc_renderer_create((uint32_t)size, (uint32_t)size);
  if (!v || !r) return fail(isc_last_error_message());
  if (isc_renderer_set_isosurfaces(r, surf, nsurf) || isc_renderer_set_int(r, ISC_PARAM_METHOD, method) ||
      isc_renderer_set_int(r, ISC_PARAM_INTERSECT, ISC_INTERSECT_LINEAR) ||
      isc_renderer_set_int(r, ISC_PARAM_THREADS, threads))
    return fail(isc_renderer_error_message(r));
  double turn = 5.0;
  for (int a = 13; a < argc; ++a) {
    if (sscanf(argv[a], "turn=%lf", &turn) == 1) continue;
    char kind;
    int param;
    double value;
    if (sscanf(argv[a], "%c:%d=%lf", &kind, &param, &value) != 3 || (kind != 'i' && kind != 'f'))
      return fail("a parameter is i:PARAM=VALUE or f:PARAM=VALUE");
    const isc_status st = kind == 'i' ? isc_renderer_set_int(r, (isc_param)param, (int)value)
                                      : isc_renderer_set_float(r, (isc_param)param, (float)value);
    if (st != ISC_OK) return fail(isc_renderer_error_message(r));
  }
  unsigned char* rgba = malloc((size_t)size * size * 4);
  float* depth = malloc((size_t)size * size * 4);
  double* ms = malloc(sizeof(double) * (size_t)frames);
  if (!rgba || !depth || !ms) return fail("out of memory");
  isc_frame_buffers fb;
  isc_frame_buffers_init(&fb);
  fb.rgba = rgba;
  fb.rgba_pitch = (size_t)size * 4;
  fb.depth = depth;
  fb.depth_pitch = (size_t)size * 4;
  const double c[3] = {(dims[0] - 1) / 2.0, (dims[1] - 1) / 2.0, (dims[2] - 1) / 2.0};
  const double up[3] = {0, 0, 1};
  const double radius = 0.5 * sqrt(4 * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]));
  const double dist = radius / sin(15.0 * M_PI / 180.0);  /* the sphere fills the view */
  for (int i = 0; i <= frames; ++i) {
    char token;
    if (read(in, &token, 1) != 1) return fail("lost the other side");
    const double az = (30.0 + turn * i) * M_PI / 180.0, el = 20.0 * M_PI / 180.0;
    const double eye[3] = {c[0] + dist * cos(el) * sin(az), c[1] - dist * cos(el) * cos(az),
                           c[2] + dist * sin(el)};
    isc_camera cam;
    if (isc_camera_look_at(&cam, eye, c, up, 30.0, 1.0, dist - radius * 1.01, dist + radius * 1.01) ||
        isc_renderer_set_camera(r, &cam))
      return fail("camera");
    const double t0 = now_ms();
    if (isc_renderer_render(r, v, &fb, NULL) != ISC_OK) return fail(isc_renderer_error_message(r));
    if (i > 0) ms[i - 1] = now_ms() - t0;
    /* After the second side's last frame nobody waits: the first may be
       gone, so that write may fail (SIGPIPE is ignored above). */
    if (write(out, &token, 1) != 1 && i < frames) return fail("lost the other side");
  }
  for (int i = 0; i < frames; ++i) printf("%.4f\n", ms[i]);
  isc_renderer_destroy(r);
  isc_volume_destroy(v);
  free(vox);
  free(rgba);
  free(depth);
  free(ms);
  return 0;
}
