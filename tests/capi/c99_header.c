/*
 * c99_header.c: the public header compiled as strict C99 (-std=c99
 * -pedantic -Werror -Wall -Wextra), and a real C program that renders a
 * sphere through the library and checks the result.
 * Exit status 0 on success, 1 on any failure (each printed).
 */
#include "isocast.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;

#define CHECK(cond, ...)                                  \
  do {                                                    \
    if (!(cond)) {                                        \
      fprintf(stderr, "c99_header: FAILED %s: ", #cond);  \
      fprintf(stderr, __VA_ARGS__);                       \
      fprintf(stderr, "\n");                              \
      ++failures;                                         \
    }                                                     \
  } while (0)

enum { N = 24, W = 48, H = 40 };

int main(void) {
  float *voxels;
  isc_volume_desc desc;
  isc_volume *vol;
  isc_renderer *ren;
  isc_camera cam;
  isc_isosurface surface;
  isc_frame_buffers fb;
  isc_frame_stats stats;
  uint8_t *rgba;
  float *depth;
  isc_status st;
  double eye[3] = {11.5, -50.0, 11.5}, center[3] = {11.5, 11.5, 11.5}, up[3] = {0, 0, 1};
  double vmin = 0, vmax = 0;
  int i, j, k, hits = 0, x, y;
  const double radius = 8.0;

  printf("isocast %s (header %s, %u)\n", isc_version_string(), ISC_VERSION_STRING,
         (unsigned)ISC_VERSION_NUMBER);
  CHECK(isc_version_number() == ISC_VERSION_NUMBER, "library %u vs header %u",
        isc_version_number(), (unsigned)ISC_VERSION_NUMBER);
  CHECK(strcmp(isc_status_string(ISC_OK), "") != 0, "status string of ISC_OK is empty");

  /* A sphere distance field: value = radius - distance to the centre. */
  voxels = (float *)malloc(sizeof(float) * N * N * N);
  if (!voxels) return 1;
  for (k = 0; k < N; ++k)
    for (j = 0; j < N; ++j)
      for (i = 0; i < N; ++i) {
        double dx = i - 11.5, dy = j - 11.5, dz = k - 11.5;
        voxels[i + N * (j + N * k)] = (float)(radius - sqrt(dx * dx + dy * dy + dz * dz));
      }

  isc_volume_desc_init(&desc);
  CHECK(desc.struct_size == sizeof desc, "struct_size %u", (unsigned)desc.struct_size);
  desc.type = ISC_VOXEL_FLOAT32;
  desc.data = voxels;
  desc.data_bytes = sizeof(float) * N * N * N;
  desc.dims[0] = desc.dims[1] = desc.dims[2] = N;
  vol = isc_volume_create(&desc);
  CHECK(vol != NULL, "isc_volume_create: %s", isc_last_error_message());
  if (!vol) {
    free(voxels);
    return 1;
  }
  CHECK(isc_last_status() == ISC_OK, "last status after success: %d", (int)isc_last_status());
  st = isc_volume_value_range(vol, &vmin, &vmax);
  /* The nearest voxels lie sqrt(3)/2 from the centre: max 8 - 0.866. */
  CHECK(st == ISC_OK && fabs(vmax - (radius - sqrt(0.75))) < 1e-5 && vmin < -10.0, "range %g..%g",
        vmin, vmax);

  ren = isc_renderer_create(W, H);
  CHECK(ren != NULL, "isc_renderer_create: %s", isc_last_error_message());
  if (!ren) {
    isc_volume_destroy(vol);
    free(voxels);
    return 1;
  }
  st = isc_camera_look_at(&cam, eye, center, up, 30.0, (double)W / H, 1.0, 200.0);
  CHECK(st == ISC_OK, "isc_camera_look_at: %s", isc_status_string(st));
  st = isc_renderer_set_camera(ren, &cam);
  CHECK(st == ISC_OK, "set_camera: %s", isc_renderer_error_message(ren));
  surface.value = 0.0f;
  surface.rgba[0] = 1.0f;
  surface.rgba[1] = 0.8f;
  surface.rgba[2] = 0.6f;
  surface.rgba[3] = 1.0f;
  st = isc_renderer_set_isosurfaces(ren, &surface, 1);
  CHECK(st == ISC_OK, "set_isosurfaces: %s", isc_renderer_error_message(ren));
  st = isc_renderer_set_int(ren, ISC_PARAM_INTERSECT, ISC_INTERSECT_EXACT);
  CHECK(st == ISC_OK, "set_int: %s", isc_renderer_error_message(ren));
  st = isc_renderer_set_float(ren, ISC_PARAM_STEP, 0.5f);
  CHECK(st == ISC_OK, "set_float: %s", isc_renderer_error_message(ren));

  rgba = (uint8_t *)calloc((size_t)W * H * 4, 1);
  depth = (float *)calloc((size_t)W * H, sizeof(float));
  if (!rgba || !depth) return 1;
  isc_frame_buffers_init(&fb);
  fb.rgba = rgba;
  fb.rgba_pitch = (size_t)W * 4;
  fb.depth = depth;
  fb.depth_pitch = (size_t)W * sizeof(float);
  fb.depth_mode = ISC_DEPTH_EYE;
  isc_frame_stats_init(&stats);
  st = isc_renderer_render(ren, vol, &fb, &stats);
  CHECK(st == ISC_OK, "render: %s: %s", isc_status_string(st), isc_renderer_error_message(ren));

  for (y = 0; y < H; ++y)
    for (x = 0; x < W; ++x) {
      float d = depth[y * W + x];
      if (!isinf(d)) {
        ++hits;
        /* The eye is 61.5 from the centre: the sphere's front lies at
         * 53.5 .. 61.5 eye depth. */
        CHECK(isfinite(d) && d > 53.0f && d < 61.6f, "depth %g at (%d,%d)", d, x, y);
        CHECK(rgba[(y * W + x) * 4 + 3] == 255, "alpha %d at (%d,%d)",
              rgba[(y * W + x) * 4 + 3], x, y);
      }
    }
  /* The centre pixel looks straight at the sphere; a corner misses it. */
  CHECK(isfinite(depth[(H / 2) * W + W / 2]), "centre pixel missed");
  CHECK(fabs(depth[(H / 2) * W + W / 2] - 53.5) < 0.5, "centre depth %g, expected ~53.5",
        depth[(H / 2) * W + W / 2]);
  CHECK(isinf(depth[0]) && depth[0] > 0, "corner pixel depth %g, expected +inf", depth[0]);
  CHECK(hits > 50, "only %d pixels hit", hits);
  CHECK(stats.rays_hit == (uint64_t)hits, "stats.rays_hit %lu vs %d",
        (unsigned long)stats.rays_hit, hits);
  printf("c99_header: %d of %d pixels hit, %.3f ms\n", hits, W * H, stats.ms_total);
  /* Since v0.4: at least the renderer's handle; 0 for NULL. */
  CHECK(isc_renderer_memory_bytes(ren) > 0, "renderer memory_bytes is 0");
  CHECK(isc_renderer_memory_bytes(NULL) == 0, "memory_bytes(NULL) is not 0");

  isc_renderer_destroy(ren);
  isc_volume_destroy(vol);
  isc_renderer_destroy(NULL);
  isc_volume_destroy(NULL);
  free(rgba);
  free(depth);
  free(voxels);
  if (failures) fprintf(stderr, "c99_header: %d check(s) failed\n", failures);
  return failures ? 1 : 0;
}
