/* ProbeTool: a chrome ball beside an AprilTag as a live HDR light probe.
 *
 * This is the one public C ABI of the native plugin (libprobetool.so). Nothing else leaves
 * the library: no OpenCV, Ceres, mrcal or apriltag type, and no C++ exception.
 *
 * The contract, for every function below unless its comment says otherwise:
 * - Returns a pt_status. On anything but PT_OK, pt_last_error() holds a message naming the
 *   argument, file or field at fault, and every output argument is left untouched (outputs
 *   that are handles stay NULL).
 * - Handles are opaque. Each *_create / *_load has one *_destroy, which accepts NULL.
 *   A handle returned through an out argument is owned by the caller.
 * - Options structs start with `struct_size`: set it to sizeof(the struct) after filling the
 *   struct with its *_defaults() function. Older callers with smaller structs stay valid.
 * - Output buffers are caller-allocated with an explicit capacity (in elements, not bytes,
 *   unless the name says _bytes). A too small buffer gives PT_ERROR_BUFFER_TOO_SMALL and the
 *   message says the size needed.
 * - Thread safety: functions are reentrant. A handle may be used from several threads only
 *   for const (read-only) calls; calls that take a non-const handle need the caller to
 *   serialise them. The plugin keeps no global state beside the thread-local error text.
 * - Units: metres, seconds, radians unless a field's name says _deg. Radiance is linear, in
 *   the unit of docs/formats.md#radiance (a pixel of exposure t seconds and gain g reads the
 *   linear value L * t * g before the response curve and clipping).
 * - Frames: marker frame M (the world) and camera frame as in docs/conventions.md. A pose
 *   T_cm maps marker to camera: x_c = R x_m + t, R row-major.
 * - Environment maps: equirectangular in M, width = 2 x height, RGB float, row 0 the zenith
 *   +z, column u at azimuth 2 pi (u + 0.5) / W from +x toward +y.
 */
#ifndef PROBETOOL_H
#define PROBETOOL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(PROBETOOL_BUILDING)
#define PT_API __attribute__((visibility("default")))
#else
#define PT_API
#endif

/* ---------------------------------------------------------------- version and errors */

#define PT_VERSION_MAJOR 0
#define PT_VERSION_MINOR 1
#define PT_VERSION_PATCH 0

typedef enum pt_status {
    PT_OK = 0,
    PT_ERROR_INVALID_ARGUMENT = 1, /* a NULL, out of range or inconsistent argument */
    PT_ERROR_IO = 2,               /* a file could not be opened, read or written */
    PT_ERROR_FORMAT = 3,           /* a file was read but a field in it is wrong */
    PT_ERROR_BUFFER_TOO_SMALL = 4, /* an output capacity is smaller than needed */
    PT_ERROR_NOT_FOUND = 5,        /* what was searched for is not there (marker, sphere) */
    PT_ERROR_CANCELLED = 6,        /* a progress callback asked to stop */
    PT_ERROR_INTERNAL = 7          /* a bug or an exhausted resource: the message says which */
} pt_status;

/* Version of the library actually loaded (compare the major with PT_VERSION_MAJOR). Any
 * argument may be NULL. Thread-safe. */
PT_API void pt_version(int* major, int* minor, int* patch);

/* Message of the last failed call on this thread, "" if none. The pointer stays valid until
 * the next ProbeTool call on the same thread. Thread-local, never NULL. */
PT_API const char* pt_last_error(void);

/* Name of a status ("PT_ERROR_IO"). Static storage, never NULL. */
PT_API const char* pt_status_name(pt_status status);

/* Progress of long work: fraction in [0,1] and the stage's name. Return nonzero to cancel;
 * the call then returns PT_ERROR_CANCELLED. Called on the calling thread. */
typedef int (*pt_progress_fn)(void* user, double fraction, const char* stage);

/* ---------------------------------------------------------------- images */

typedef enum pt_pixel_type {
    PT_PIXEL_U8 = 0,  /* 8-bit codes, 0..255 */
    PT_PIXEL_F32 = 1  /* 32-bit float (linear radiance for HDR images) */
} pt_pixel_type;

typedef struct pt_image pt_image;

typedef struct pt_image_info {
    int32_t width, height;
    int32_t channels;      /* 1, 3 (RGB) or 4 (RGBA); channel order is always R, G, B, A */
    pt_pixel_type type;
} pt_image_info;

/* A new image of the given shape, all zero. */
PT_API pt_status pt_image_create(int32_t width, int32_t height, int32_t channels,
                                 pt_pixel_type type, pt_image** out);
/* What pt_image_load changed in an HDR file so that every value is finite and >= 0. */
typedef struct pt_load_report {
    uint32_t struct_size;
    int64_t negative_count; /* values < 0 set to 0 (lossy compression leaves small ones) */
    int64_t nan_count;      /* NaN set to 0 */
    int64_t inf_count;      /* +-Inf: +Inf set to 65504 (largest half), -Inf to 0 */
    double most_negative;   /* the smallest value seen, 0 if none was negative */
} pt_load_report;

/* Loads a PNG/JPEG (8-bit, 1 or 3 channels as stored, RGB order) or an OpenEXR file (float
 * RGB, any compression OpenEXR reads, half or float channels, DWAB included). EXR values are
 * sanitised as pt_load_report says; `report` may be NULL. */
PT_API pt_status pt_image_load(const char* path, pt_load_report* report, pt_image** out);
/* Saves by extension: .png (U8, 1/3/4 channels) or .exr (F32, 1/3/4 channels, written as
 * half floats with ZIP compression unless `exr_float32` is nonzero). Values that do not fit
 * (NaN, out of range) are an error naming the first bad pixel. */
PT_API pt_status pt_image_save(const pt_image* image, const char* path, int exr_float32);
PT_API void pt_image_destroy(pt_image* image);
PT_API pt_status pt_image_get_info(const pt_image* image, pt_image_info* out);
/* Copies all pixels, row-major, interleaved channels, into `buffer` of `capacity_bytes`.
 * Needs width*height*channels*(1 or 4) bytes. */
PT_API pt_status pt_image_read_pixels(const pt_image* image, void* buffer, size_t capacity_bytes);
/* Overwrites all pixels from `buffer`, which must hold exactly the image's byte size. */
PT_API pt_status pt_image_write_pixels(pt_image* image, const void* buffer, size_t size_bytes);

/* ---------------------------------------------------------------- camera models */

typedef struct pt_camera pt_camera;

#define PT_LENSMODEL_NAME_CAPACITY 128
#define PT_MAX_INTRINSICS 64

/* A camera as mrcal describes it. `lensmodel` is an mrcal name: "LENSMODEL_PINHOLE",
 * "LENSMODEL_OPENCV4", "LENSMODEL_OPENCV5", "LENSMODEL_OPENCV8", ... `intrinsics` are
 * fx, fy, cx, cy (pixels) then the distortion terms in mrcal's (= OpenCV's) order. */
typedef struct pt_camera_desc {
    uint32_t struct_size;
    char lensmodel[PT_LENSMODEL_NAME_CAPACITY];
    int32_t num_intrinsics;
    double intrinsics[PT_MAX_INTRINSICS];
    int32_t width, height; /* imager size, pixels */
} pt_camera_desc;

PT_API void pt_camera_desc_defaults(pt_camera_desc* desc); /* 1280x720 pinhole, 60 deg h-FOV */
PT_API pt_status pt_camera_create(const pt_camera_desc* desc, pt_camera** out);
/* Reads an mrcal .cameramodel file (mrcal's own parser). */
PT_API pt_status pt_camera_load(const char* path, pt_camera** out);
/* Writes an mrcal .cameramodel file that mrcal's tools read, at full double precision
 * (extrinsics identity). */
PT_API pt_status pt_camera_save(const pt_camera* camera, const char* path);
PT_API void pt_camera_destroy(pt_camera* camera);
PT_API pt_status pt_camera_describe(const pt_camera* camera, pt_camera_desc* out);
/* Projects n camera-frame points (xyz, metres, shape n x 3) to pixels (shape n x 2), lens
 * distortion included. Points with z <= 0 give NaN pixels. */
PT_API pt_status pt_camera_project(const pt_camera* camera, const double* points, size_t n,
                                   double* pixels_out, size_t pixels_capacity);
/* Unprojects n pixels (n x 2) to unit view rays in the camera frame (n x 3). */
PT_API pt_status pt_camera_unproject(const pt_camera* camera, const double* pixels, size_t n,
                                     double* rays_out, size_t rays_capacity);

/* ---------------------------------------------------------------- poses, rigs, responses */

/* x_c = rotation * x_m + translation_m, rotation row-major. */
typedef struct pt_pose {
    double rotation[9];
    double translation_m[3];
} pt_pose;

/* Builds the pose of a camera at `eye_m` (marker frame) looking at `target_m` with image-up
 * as close to `up` as possible. */
PT_API pt_status pt_pose_look_at(const double eye_m[3], const double target_m[3],
                                 const double up[3], pt_pose* out);

#define PT_FAMILY_NAME_CAPACITY 32

/* The physical rig: the tag and the sphere beside it (docs/formats.md#rigjson). */
typedef struct pt_rig {
    uint32_t struct_size;
    char marker_family[PT_FAMILY_NAME_CAPACITY]; /* libapriltag name, "tag36h11" */
    int32_t marker_id;
    double marker_size_m;      /* edge of the black square */
    double sphere_center_m[3]; /* in the marker frame */
    double sphere_radius_m;
    double sphere_reflectance[3]; /* RGB, linear, at normal incidence */
} pt_rig;

PT_API void pt_rig_defaults(pt_rig* rig); /* tag36h11 #0, 0.10 m; 0.03 m ball at (0.12,0,0.05) */
PT_API pt_status pt_rig_load(const char* path, pt_rig* out);
PT_API pt_status pt_rig_save(const pt_rig* rig, const char* path);

/* Camera response: linear sensor value in [0,1] -> code in [0,1]. */
typedef enum pt_response_kind {
    PT_RESPONSE_LINEAR = 0,
    PT_RESPONSE_SRGB = 1,
    PT_RESPONSE_GAMMA = 2 /* code = linear^(1/gamma) */
} pt_response_kind;

typedef struct pt_response {
    pt_response_kind kind;
    double gamma; /* used by PT_RESPONSE_GAMMA only */
} pt_response;

/* ---------------------------------------------------------------- synthetic studio */

typedef struct pt_studio pt_studio;

typedef struct pt_studio_options {
    uint32_t struct_size;
    const char* hdri_path;      /* equirect EXR; its rows map to the DESIGN convention */
    double env_rotation_deg;    /* rotation of the HDRI about +z */
    double env_scale;           /* multiplies the HDRI's radiance */
    pt_rig rig;
    double table_albedo[3];     /* Lambertian table in the plane z = 0 */
    double table_half_extent_m; /* the table is a square of this half edge around the tag */
    double sphere_fresnel;      /* 0: constant reflectance; 1: Schlick rim toward 1 */
    double gain;
    pt_response response;
    double noise_sigma;         /* read noise, std-dev in linear [0,1] units */
    double shot_noise;          /* variance = shot_noise * linear value */
    int32_t supersampling;      /* n x n rays per pixel (1..4) */
    int32_t threads;            /* 0: all cores */
} pt_studio_options;

PT_API void pt_studio_options_defaults(pt_studio_options* options);
/* Loads the HDRI and precomputes what every frame shares. `camera` is copied. */
PT_API pt_status pt_studio_create(const pt_studio_options* options, const pt_camera* camera,
                                  pt_studio** out);
PT_API void pt_studio_destroy(pt_studio* studio);
/* Renders one 8-bit RGB frame as the camera sees it at pose `T_cm` with exposure time
 * `exposure_s`. `seed` drives the noise (same seed, same frame). */
PT_API pt_status pt_studio_render(const pt_studio* studio, const pt_pose* T_cm,
                                  double exposure_s, uint64_t seed, pt_image** frame_out);
/* The environment as seen from the sphere's centre, in M, float RGB, `height` rows
 * (width 2 x height), box-filtered from the HDRI with solid-angle weights. */
PT_API pt_status pt_studio_truth_environment(const pt_studio* studio, int32_t height,
                                             pt_image** env_out);
/* Unit direction (in M) toward the brightest light of the environment, and the irradiance
 * (RGB) that light alone gives a surface facing it. Either output may be NULL. */
PT_API pt_status pt_studio_dominant_light(const pt_studio* studio, double direction_out[3],
                                          double irradiance_out[3]);

typedef struct pt_sequence_options {
    uint32_t struct_size;
    int32_t frame_count;
    double fps;
    double exposures_s[8];      /* exposure cycle: frame i uses exposures_s[i % count] */
    int32_t exposure_count;
    double orbit_radius_m;      /* camera orbit around the rig's midpoint */
    double orbit_height_m;
    double orbit_start_deg, orbit_sweep_deg;
    uint64_t seed;
    int32_t truth_env_height;   /* rows of truth/env.exr */
} pt_sequence_options;

PT_API void pt_sequence_options_defaults(pt_sequence_options* options);
/* Renders a sequence on an orbit into `out_dir` (created if missing): frame_NNNNN.png,
 * frames.json, camera.cameramodel, rig.json, truth/poses.json, truth/env.exr and
 * truth/light.json (docs/formats.md). */
PT_API pt_status pt_studio_write_sequence(const pt_studio* studio,
                                          const pt_sequence_options* options,
                                          const char* out_dir, pt_progress_fn progress,
                                          void* progress_user);

/* ---------------------------------------------------------------- unwrap */

typedef struct pt_unwrap_options {
    uint32_t struct_size;
    int32_t env_height;          /* rows of the output map (width 2 x height) */
    pt_response response;        /* inverse applied to the frame's codes before sampling */
    double exposure_s, gain;     /* divide the linear value by exposure_s * gain */
    double min_cos_incidence;    /* texels whose view ray meets the sphere more grazing than
                                    this get no confidence */
} pt_unwrap_options;

PT_API void pt_unwrap_options_defaults(pt_unwrap_options* options);
/* Unwraps the sphere seen in `frame` (8-bit RGB) into the world environment map with exact
 * perspective: for each texel direction d, the point of the sphere that reflects the camera
 * ray toward d, sampled through the lens model and divided by the sphere's reflectance.
 * Outputs (caller owns): env (float RGB) and confidence (float, 1 channel, [0,1]); texels
 * with zero confidence hold 0. `confidence_out` may be NULL. */
PT_API pt_status pt_unwrap(const pt_image* frame, const pt_camera* camera, const pt_rig* rig,
                           const pt_pose* T_cm, const pt_unwrap_options* options,
                           pt_image** env_out, pt_image** confidence_out);

/* ---------------------------------------------------------------- lighting */

/* Projects the radiance of an environment map on the 9 real SH basis functions, in the
 * order (0,0) (1,-1) (1,0) (1,1) (2,-2) (2,-1) (2,0) (2,1) (2,2), Y00 = 0.282095, as 9 RGB
 * triples (coeffs_out[3*k + c]). `weights` (1 channel, same size, may be NULL) gives each
 * texel's confidence; with weights, texels of zero weight do not count and the rest are
 * renormalised over the covered solid angle. */
PT_API pt_status pt_sh9_project(const pt_image* env, const pt_image* weights,
                                double coeffs_out[27]);

/* ---- hdr */

/* HDR from exposure brackets (docs/formats.md#responsejson, #merged-exr). A folder of frames
 * is a frames.json (docs/formats.md#framesjson) and its 8-bit RGB frames. */

typedef struct pt_hdr_calibrate_options {
    uint32_t struct_size;
    double smoothness;       /* weight of the curve's second differences against the data */
    int32_t bins;            /* code bins the sample pixels are spread over (4..256) */
    int32_t samples_per_bin; /* per bin and per frame */
    uint64_t seed;           /* sample selection */
} pt_hdr_calibrate_options;

typedef struct pt_hdr_calibration_report {
    uint32_t struct_size;
    int32_t frame_count;
    int32_t samples[3];          /* sample pixels used per channel R, G, B */
    double rms_log_residual[3];  /* weighted rms of ln f^-1(code) - ln(E t g), per channel */
} pt_hdr_calibration_report;

PT_API void pt_hdr_calibrate_options_defaults(pt_hdr_calibrate_options* options);
/* Recovers the camera's response per channel from the static bracket in `frames_dir`
 * (Debevec and Malik's least squares, hat weights, smoothness term) and writes it to
 * `response_out` as response.json: 256 linear values per channel, code 255 = 1. `options` and
 * `report` may be NULL. Needs >= 2 frames of one static scene at different exposures. */
PT_API pt_status pt_hdr_calibrate_response(const char* frames_dir, const pt_hdr_calibrate_options* options,
                                           const char* response_out, pt_hdr_calibration_report* report);

/* Reads a response.json (or a parametric {"kind": ...} one) as 3 x 256 linear values,
 * channel-major (linear_out[256 * c + code]). */
PT_API pt_status pt_hdr_response_load(const char* path, float* linear_out, size_t capacity);

typedef struct pt_hdr_merge_options {
    uint32_t struct_size;
    int32_t low_code;           /* codes <= low_code are near-black: excluded (default 5) */
    int32_t high_code;          /* codes >= high_code are clipped: excluded (default 250) */
    int32_t exposure_weighting; /* nonzero: weight hat(code) x exposure x gain (default 1) */
    int32_t threads;            /* 0: all cores; default 1 */
} pt_hdr_merge_options;

typedef enum pt_hdr_response_source {
    PT_HDR_RESPONSE_FILE = 0,        /* the response file given */
    PT_HDR_RESPONSE_FRAMES_JSON = 1, /* frames.json's "response" */
    PT_HDR_RESPONSE_ASSUMED_SRGB = 2 /* neither: the sRGB curve was assumed */
} pt_hdr_response_source;

typedef struct pt_hdr_merge_report {
    uint32_t struct_size;
    int32_t frame_count;
    pt_hdr_response_source response_source;
    double min_exposure_s, max_exposure_s;
    int64_t clipped_pixels;    /* pixels clipped in some channel at every exposure */
    int64_t unmeasured_pixels; /* pixels near-black in some channel at every exposure */
    double max_radiance;       /* largest merged value (a lower bound where clipped) */
} pt_hdr_merge_report;

PT_API void pt_hdr_merge_options_defaults(pt_hdr_merge_options* options);
/* Merges the static bracket in `frames_dir` into linear radiance (unit of
 * docs/conventions.md#radiance) and writes it as a float RGB EXR to `exr_out` with the header
 * attributes probetool.exposures_s, probetool.gains, probetool.response and
 * probetool.radiance_unit. `response_path` may be NULL: frames.json's response, else sRGB
 * (the report says which). `clipped_out` (may be NULL) gets a 1-channel EXR: bit c (1, 2, 4)
 * set where channel c clipped at every exposure (the radiance there is a lower bound).
 * `options` and `report` may be NULL. */
PT_API pt_status pt_hdr_merge(const char* frames_dir, const char* response_path, const pt_hdr_merge_options* options,
                              const char* exr_out, const char* clipped_out, pt_hdr_merge_report* report);

#define PT_HDR_MAX_CLIPPED_LIGHTS 8
#define PT_HDR_WHY_CAPACITY 128

/* A light that clipped even at the shortest exposure (every frame that saw it). */
typedef struct pt_hdr_clipped_light {
    double direction[3];              /* unit, in M: centroid of its clipped texels */
    double solid_angle_sr;            /* of its clipped texels */
    int32_t texels;
    double irradiance_lower_bound[3]; /* RGB: the light gives a surface facing it at least this */
    int32_t recovered;                /* nonzero: irradiance_recovered holds the estimate */
    double irradiance_recovered[3];   /* RGB, from the sphere's shadow on the table */
    char why_not_recovered[PT_HDR_WHY_CAPACITY]; /* "" when recovered; NUL-terminated */
} pt_hdr_clipped_light;

typedef struct pt_hdr_direction_merge_options {
    uint32_t struct_size;
    int32_t env_height;          /* rows of the world map (width 2 x height), default 128 */
    double min_cos_incidence;    /* as pt_unwrap_options */
    pt_hdr_merge_options merge;  /* codes excluded, weighting, threads */
} pt_hdr_direction_merge_options;

typedef struct pt_hdr_direction_merge_report {
    uint32_t struct_size;
    int32_t frame_count;
    pt_hdr_response_source response_source;
    int32_t static_camera;       /* nonzero: all poses equal (the table shadow was tried) */
    double coverage;             /* fraction of texels with confidence > 0 */
    int64_t clipped_texels;      /* texels clipped in some channel in every frame that saw them */
    int32_t clipped_light_count; /* all found; the first PT_HDR_MAX_CLIPPED_LIGHTS are listed */
    pt_hdr_clipped_light clipped_lights[PT_HDR_MAX_CLIPPED_LIGHTS]; /* brightest bound first */
} pt_hdr_direction_merge_report;

PT_API void pt_hdr_direction_merge_options_defaults(pt_hdr_direction_merge_options* options);
/* Merges the bracket in `frames_dir` in the world map's direction space: each frame unwrapped
 * at its own pose (poses[i] = T_cm of frames.json's frame i, `pose_count` = its number of
 * frames), linearised with the response before interpolation, then merged texel by texel with
 * weight confidence x hat(code) x exposure x gain, so a camera moving between exposures does
 * not ghost. Writes the map (float RGB EXR, attributes as pt_hdr_merge plus probetool.frame =
 * M) to `env_out`, and its confidence (1 channel) to `confidence_out` (may be NULL). Lights
 * clipped at every exposure are reported with a lower bound and, for a static camera whose
 * frames show the sphere's shadow on the table, recovered from it. `response_path`, `options`
 * and `report` may be NULL. */
PT_API pt_status pt_hdr_merge_directions(const char* frames_dir, const char* response_path, const pt_camera* camera,
                                         const pt_rig* rig, const pt_pose* poses, size_t pose_count,
                                         const pt_hdr_direction_merge_options* options, const char* env_out,
                                         const char* confidence_out, pt_hdr_direction_merge_report* report);

#ifdef __cplusplus
}
#endif

#endif /* PROBETOOL_H */
