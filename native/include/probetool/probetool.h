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
 *   struct with its *_defaults() function. Older callers with smaller structs stay valid when
 *   their size is one a release of this header had (the library keeps the list); any other
 *   size matches no layout and gives PT_ERROR_INVALID_ARGUMENT.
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

/* ---------------------------------------------------------------- photographs */
/* Photos as cameras write them: JPEG, PNG, TIFF (8/16-bit) and camera RAW (DNG, CR2, NEF,
 * ARW, decoded linear by LibRaw), with their EXIF (exiv2; LibRaw's for RAW where EXIF lacks
 * a field). Each metadata field has a has_ flag: 0 when the file does not hold it. */

#define PT_PHOTO_TEXT_CAPACITY 64

typedef enum pt_photo_format {
    PT_PHOTO_JPEG = 0,
    PT_PHOTO_PNG = 1,
    PT_PHOTO_TIFF = 2,
    PT_PHOTO_RAW = 3 /* DNG, CR2, NEF, ARW and the rest LibRaw reads */
} pt_photo_format;

typedef struct pt_photo_metadata {
    uint32_t struct_size;
    int32_t has_exposure_s;        double exposure_s;        /* ExposureTime, s */
    int32_t has_iso;               double iso;               /* ISOSpeedRatings */
    int32_t has_gain;              double gain;              /* iso / 100 (ISO 100 = gain 1) */
    int32_t has_f_number;          double f_number;          /* FNumber */
    int32_t has_focal_length_mm;   double focal_length_mm;   /* FocalLength */
    int32_t has_focal_length_35mm; double focal_length_35mm; /* FocalLengthIn35mmFilm */
    /* FocalPlaneX/YResolution in pixels per mm, and the sensor size they give (mm). */
    int32_t has_focal_plane_px_per_mm_x; double focal_plane_px_per_mm_x;
    int32_t has_focal_plane_px_per_mm_y; double focal_plane_px_per_mm_y;
    int32_t has_sensor_width_mm;   double sensor_width_mm;
    int32_t has_sensor_height_mm;  double sensor_height_mm;
    int32_t has_orientation;       int32_t orientation;      /* EXIF Orientation 1..8 */
    int32_t has_make;  char make[PT_PHOTO_TEXT_CAPACITY];    /* UTF-8, NUL-terminated, cut to fit */
    int32_t has_model; char model[PT_PHOTO_TEXT_CAPACITY];
} pt_photo_metadata;

typedef struct pt_photo_info {
    uint32_t struct_size;
    pt_photo_format format;
    int32_t width, height;  /* of the image pt_photo_load gives with the same options */
    int32_t channels;       /* 1, 3 (RGB) or 4 (RGBA) */
    int32_t bits;           /* 8 or 16 per channel as stored */
    int32_t linear;         /* nonzero: values proportional to radiance (RAW), no response curve needed */
    pt_photo_metadata metadata;
} pt_photo_info;

typedef struct pt_photo_options {
    uint32_t struct_size;
    int64_t max_pixels;        /* refuse larger images before decoding (default 400 Mpx) */
    int32_t apply_orientation; /* turn the pixels as EXIF Orientation says (default 0: as stored) */
    int32_t raw_half_size;     /* RAW: half-size decode, one pixel per 2x2 Bayer block (default 0) */
} pt_photo_options;

PT_API void pt_photo_options_defaults(pt_photo_options* options);
/* Format, size and metadata of a photo without decoding its pixels. `options` may be NULL. */
PT_API pt_status pt_photo_info_read(const char* path, const pt_photo_options* options, pt_photo_info* out);
/* Decodes a photo: 8-bit files as PT_PIXEL_U8 codes; 16-bit files and RAW as PT_PIXEL_F32,
 * value = code / 65535 (RAW: linear, 1 = the sensor's white level, camera white balance,
 * linear sRGB primaries). `info_out` may be NULL. Corrupt, truncated, empty or oversized files
 * are PT_ERROR_FORMAT, missing ones PT_ERROR_IO, the message naming the file. */
PT_API pt_status pt_photo_load(const char* path, const pt_photo_options* options, pt_image** image_out,
                               pt_photo_info* info_out);
/* Writes a PT_PIXEL_U8 RGB image as a JPEG (quality 1..100) with the EXIF fields of
 * `metadata` whose has_ flag is set (NULL: none). */
PT_API pt_status pt_photo_write_jpeg(const pt_image* rgb8, const char* path, int32_t quality,
                                     const pt_photo_metadata* metadata);
/* Writes a PT_PIXEL_F32 RGB image of linear values in [0,1] (1 = white level) as a DNG
 * (LinearRaw, 16 bits, identity colour: the values are linear sRGB) with the EXIF fields of
 * `metadata` (NULL: none), for tests and for tools that make RAW files pt_photo_load reads. */
PT_API pt_status pt_photo_write_dng(const pt_image* linear_rgb, const char* path, const pt_photo_metadata* metadata);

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
    /* Appended: the reflectance's rise toward grazing incidence, in [0, 1]: R(i) = R0 + (1 - R0)
     * w (1 - cos i)^5 per channel, w this value. 1 (default, as rig.json without "fresnel"):
     * Schlick's Fresnel, a real ball (chrome rises from R0 toward 1 at the rim; black glossy
     * from R0 ~ 0.04); 0: constant, an idealised mirror. The studio films with R(i), the unwrap
     * divides by it. A caller struct too small to hold it gets 0 (the constant it was written for). */
    double sphere_fresnel;
} pt_rig;

PT_API void pt_rig_defaults(pt_rig* rig); /* tag36h11 #0, 0.10 m; 0.03 m ball at (0.12,0,0.05) */
/* Set out->struct_size first (sizeof(pt_rig); an older, smaller size receives the fields it
 * has), as for every pt_rig this ABI writes (rig_out of the calibrations too). */
PT_API pt_status pt_rig_load(const char* path, pt_rig* out);
PT_API pt_status pt_rig_save(const pt_rig* rig, const char* path);

/* ---- two spheres: a second ball at a known place (rig.json "second_sphere",
 * docs/formats.md#rigjson); the lights both balls see are triangulated. Kept out of pt_rig,
 * which pt_studio_options embeds, so that no existing struct changes. */
typedef struct pt_second_sphere {
    uint32_t struct_size;
    int32_t present;           /* nonzero: the rig has a second ball (the fields below hold) */
    double center_m[3];        /* in the marker frame */
    double radius_m;
    double reflectance[3];     /* RGB, linear, at normal incidence (chrome 0.8, black glossy 0.04) */
    double fresnel;            /* as pt_rig.sphere_fresnel */
} pt_second_sphere;
/* Reads rig.json's second_sphere (present = 0 when it has none). Errors name the file and field. */
PT_API pt_status pt_rig_load_second_sphere(const char* path, pt_second_sphere* out);
/* Sets (present = 0: removes) the second_sphere of the rig.json at `path` (written by
 * pt_rig_save), keeping its other fields. */
PT_API pt_status pt_rig_save_second_sphere(const char* path, const pt_second_sphere* second);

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
    const char* hdri_path;      /* equirect EXR; its rows map to docs/conventions.md */
    double env_rotation_deg;    /* rotation of the HDRI about +z */
    double env_scale;           /* multiplies the HDRI's radiance */
    pt_rig rig;
    double table_albedo[3];     /* Lambertian table in the plane z = 0 */
    double table_half_extent_m; /* the table is a square of this half edge around the tag */
    double gain;
    pt_response response;
    double noise_sigma;         /* read noise, std-dev in linear [0,1] units */
    double shot_noise;          /* variance = shot_noise * linear value */
    int32_t supersampling;      /* n x n rays per pixel (1..4) */
    int32_t threads;            /* 0: all cores */
    int32_t mirror_reflects_table; /* nonzero: rays the sphere reflects onto the table (within its
                                      extent) see the table, the tag and the sphere's shadow as a
                                      camera ray does, times the reflectance (and Fresnel); then
                                      the truth environment then holds the table below the
                                      horizon, as the sphere's centre sees it. Default 1. */
    /* The realistic world, appended (docs/formats.md); each on by default, 0 turns it off. */
    int32_t support;               /* what holds the ball: pt_support; PT_SUPPORT_POST */
    double support_radius_m;       /* the support's radius; 0: post 4 mm, ring 0.8 x sphere radius */
    double support_albedo[3];      /* the support's Lambertian albedo; 0.05 */
    int32_t camera_body;           /* nonzero (default): the camera and the person behind it are
                                      mirrored near the ball's centre (never in the truth) */
    double vignetting;             /* strength s in [0, 1]: radiance x (1 - s (1 - cos^4 a)); 0.4 */
    double chromatic_aberration;   /* lateral: red magnified by 1 + k, blue by 1 - k about the
                                      principal point; |k| <= 0.02; 0.0008 */
    double white_balance_drift;    /* red and blue gains 1 + a sin(2 pi i / P + phase) in
                                      sequences; a in [0, 0.5]; 0.03 */
    double white_balance_period_frames; /* P; 150 */
    int32_t motion_blur;           /* nonzero (default): a sequence's frame averages the orbit's
                                      poses over its exposure (needs supersampling >= 2) */
    double lens_blur_px;           /* optical blur: a Gaussian PSF of this sigma (px) in linear
                                      light before encoding, in [0, 5]; 0 (default): none */
} pt_studio_options;

typedef enum pt_support {
    PT_SUPPORT_NONE = 0, /* nothing (the ball floats, or rests on the table at z = radius) */
    PT_SUPPORT_POST = 1, /* a thin dark post */
    PT_SUPPORT_RING = 2  /* a short wide dark tube the ball sits in */
} pt_support;

PT_API void pt_studio_options_defaults(pt_studio_options* options);
/* Loads the HDRI and precomputes what every frame shares. `camera` is copied. */
PT_API pt_status pt_studio_create(const pt_studio_options* options, const pt_camera* camera,
                                  pt_studio** out);
PT_API void pt_studio_destroy(pt_studio* studio);
/* Renders one 8-bit RGB frame as the camera sees it at pose `T_cm` with exposure time
 * `exposure_s`: a still frame at neutral white balance (the lens's effects included). `seed`
 * drives the noise (same seed, same frame). */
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

/* ---- two spheres in the studio: its second ball and near-field lights (scene content, which
 * the ideal studio keeps). A point light is an emitting sphere of uniform radiance; rays that
 * meet it see it, it lights the table (1/d^2, shadowed by the balls), not the support nor the
 * camera body. Sequences write truth/point_lights.json and truth/env_second_sphere.exr. */
typedef struct pt_point_light {
    double position_m[3]; /* in M, above the table, off the balls */
    double radius_m;      /* (0, 1) */
    double radiance[3];   /* linear RGB, the unit of docs/conventions.md */
} pt_point_light;
/* As pt_studio_create, with `second_sphere` (may be NULL or present = 0) and `light_count`
 * point lights (`lights` may be NULL when 0). */
PT_API pt_status pt_studio_create_two_spheres(const pt_studio_options* options, const pt_camera* camera,
                                              const pt_second_sphere* second_sphere, const pt_point_light* lights,
                                              size_t light_count, pt_studio** out);
/* A point light from its text, as `simulate --point-light` and the studio: source's point-light
 * option take it: "X,Y,Z,R,L" (a grey lamp) or "X,Y,Z,R,LR,LG,LB" (metres in M, linear radiance).
 * Only the numbers are checked (5 or 7, each finite); pt_studio_create_two_spheres checks where
 * the light may be. PT_ERROR_INVALID_ARGUMENT with a message that starts with `name` (the option
 * the text came from, e.g. "--point-light"); `out` is untouched on error. */
PT_API pt_status pt_point_light_parse(const char* text, const char* name, pt_point_light* out);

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
    int32_t jpeg_quality;       /* frames as JPEG of this quality (1..100) with EXIF; 0: PNG; 85 */
} pt_sequence_options;

PT_API void pt_sequence_options_defaults(pt_sequence_options* options);
/* Renders a sequence on an orbit into `out_dir` (created if missing): frame_NNNNN.jpg (or .png
 * with jpeg_quality 0), frames.json, camera.cameramodel, rig.json, truth/poses.json,
 * truth/env.exr, truth/light.json and truth/effects.json (docs/formats.md). Its frames drift in
 * white balance and are motion-blurred when the studio says so. */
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

/* ---- marker and sphere */

/* Follows the rig's AprilTag (libapriltag) frame after frame and gives its pose T_cm.
 * Corner order everywhere: 0 = (-s/2,-s/2,0) bottom-left, 1 = (+s/2,-s/2,0) bottom-right,
 * 2 = (+s/2,+s/2,0) top-right, 3 = (-s/2,+s/2,0) top-left in the marker frame (s = edge of
 * the black square). Pixel coordinates: integer values at pixel centres (mrcal's). */
typedef struct pt_marker_tracker pt_marker_tracker;

typedef struct pt_marker_options {
    uint32_t struct_size;
    /* libapriltag's detector */
    float decimation;          /* quad_decimate, [1, 16]: quads found at 1/decimation resolution */
    float sigma;               /* quad_sigma, pixels of Gaussian blur before segmentation */
    int32_t threads;           /* nthreads, 1..64 */
    int32_t refine_edges;      /* nonzero: snap decimated quads to full-resolution edges */
    double decode_sharpening;
    int32_t max_hamming;       /* bit errors corrected, 0..2 */
    /* tracking mode: search a crop around the last corners (expanded on every side by
     * roi_margin x their bounding box, at least roi_min_margin_px) before the full frame;
     * crops above roi_max_fraction of the frame are skipped for the full frame */
    int32_t tracking;
    double roi_margin;
    int32_t roi_min_margin_px;
    double roi_max_fraction;
    int32_t refine_iterations; /* Gauss-Newton on the corner reprojection error, 0..100 */
    /* exponential pose smoothing, alpha in (0,1]: lag (1 - alpha) / alpha frames at constant
     * velocity (1: off); jumps above these reset the filter; the previous frame's pose picks
     * between the tag's two planar solutions only when the nearer is within
     * reset_rotation_deg of it (else the lower corner error decides) */
    double smoothing_alpha;
    double reset_translation_m;
    double reset_rotation_deg;
    /* edge refinement: the pose refined on the black square's edges found in linear values
     * (the response inverted), which removes the bias a gamma curve gives 8-bit corners */
    int32_t edge_refine;
    pt_response response;      /* the frame's response curve */
    int32_t edge_samples;      /* points per edge, 2..64 */
    double edge_search_px;     /* search window, [1, 20], capped at 0.45 of a tag cell */
} pt_marker_options;

PT_API void pt_marker_options_defaults(pt_marker_options* options);
/* A tracker for `rig`'s tag (family, id, size) seen by `camera` (copied). `options` may be
 * NULL (defaults). */
PT_API pt_status pt_marker_tracker_create(const pt_camera* camera, const pt_rig* rig,
                                          const pt_marker_options* options,
                                          pt_marker_tracker** out);
PT_API void pt_marker_tracker_destroy(pt_marker_tracker* tracker);
/* Forgets the last corners, pose and filter state (the next frame is searched in full). */
PT_API pt_status pt_marker_tracker_reset(pt_marker_tracker* tracker);

typedef struct pt_marker_result {
    uint32_t struct_size;
    int32_t found;             /* 0: the tag is not in this frame; the rest is then 0 */
    int32_t tracked;           /* found inside the tracking crop */
    int32_t fell_back;         /* the crop missed and the full frame was searched */
    int32_t search_region[4];  /* x, y, width, height of the last region searched, pixels */
    double corners_px[8];      /* corner i at (corners_px[2i], corners_px[2i+1]), order above */
    pt_pose pose;              /* smoothed: for rendering */
    pt_pose pose_raw;          /* refined, unsmoothed: for measuring */
    double reprojection_rms_px; /* libapriltag's corners vs the corner-fitted pose */
    double alternative_rms_px; /* the other planar solution's error; +inf if there is none */
    int32_t hamming;
    double decision_margin;
    int32_t filter_reset;      /* the smoothing restarted at this frame's pose */
    double detect_ms, pose_ms; /* time of the two steps */
    int32_t edge_points;       /* edge points the pose was refined on (0: corners only) */
    double edge_rms_px;        /* their RMS distance to the projected edges */
} pt_marker_result;

/* Tracks one frame (8-bit, 1, 3 or 4 channels, the camera's size). A frame without the tag
 * is not an error: PT_OK with out->found = 0. `out->struct_size` must be set; fields past it
 * are not written. Not thread-safe per tracker (it keeps the last pose). */
PT_API pt_status pt_marker_tracker_track(pt_marker_tracker* tracker, const pt_image* frame,
                                         pt_marker_result* out);
/* no managed binding (the probe tracks the tag inside pt_probe_process; .NET embeds pt_probe or pt_live_probe): pt_marker_options_defaults, pt_marker_tracker_create, pt_marker_tracker_destroy, pt_marker_tracker_reset, pt_marker_tracker_track */

typedef struct pt_sphere_options {
    uint32_t struct_size;
    int32_t refine;            /* nonzero: fit the silhouette to the ball's edge in the frame */
    int32_t samples;           /* outline points and edge searches, 8..4096 */
    double search_px;          /* first pass: edge searched within +-search_px of the outline */
    double second_search_px;   /* second pass around the first fit (0: one pass) */
    int32_t iterations;        /* Gauss-Newton iterations per pass */
    int32_t fit_depth;         /* nonzero: also move the centre along the line of sight (the
                                  silhouette's distance is weak; default 0 keeps the pose's) */
    pt_response response;      /* the frame's response: edges are found in linear values */
    /* guards: below these the predicted centre is kept (refined = 0) */
    int32_t min_edge_points;
    double min_edge_fraction;
    double max_correction_radii; /* largest accepted correction, in sphere radii */
    double max_rms_px;           /* largest accepted inlier RMS edge-outline distance */
} pt_sphere_options;

PT_API void pt_sphere_options_defaults(pt_sphere_options* options);

typedef enum pt_sphere_fit {
    PT_SPHERE_NOT_REQUESTED = 0,
    PT_SPHERE_REFINED = 1,
    PT_SPHERE_OUT_OF_VIEW = 2,          /* silhouette behind the camera or off the image */
    PT_SPHERE_TOO_FEW_EDGES = 3,
    PT_SPHERE_CORRECTION_TOO_LARGE = 4,
    PT_SPHERE_POOR_FIT = 5
} pt_sphere_fit;

typedef struct pt_sphere_result {
    uint32_t struct_size;
    double center_c_m[3];           /* the centre in the camera frame: refined if refined */
    double predicted_center_c_m[3]; /* R S_m + t from the pose alone */
    double center_px[2];            /* centroid of the silhouette (what a crop centres on) */
    double projected_center_px[2];  /* projection of the 3D centre (not the silhouette's middle) */
    double radius_px;               /* equivalent radius: sqrt(silhouette area / pi) */
    double bounds_px[4];            /* x, y, width, height of the silhouette */
    int32_t valid;                  /* 0: camera inside the sphere or sphere behind it */
    int32_t inside_frame;           /* the whole silhouette is inside the image */
    int32_t refined;
    pt_sphere_fit fit;              /* why (not) refined */
    int32_t edge_points, inliers;
    double fit_rms_px;
    double correction_m;            /* |refined - predicted|, also when refused */
} pt_sphere_result;

/* The rig's sphere seen at pose T_cm in `frame` (8-bit, 1, 3 or 4 channels, the camera's
 * size): its exact silhouette through the lens model and, with options->refine, the centre
 * fitted to the ball's edge. `options` may be NULL (defaults: refine on). A sphere absent
 * or not fittable is not an error: see `fit`. `out->struct_size` must be set. */
PT_API pt_status pt_sphere_locate(const pt_camera* camera, const pt_pose* T_cm, const pt_rig* rig,
                                  const pt_image* frame, const pt_sphere_options* options,
                                  pt_sphere_result* out);
/* no managed binding (run inside pt_probe_process, whose result carries the sphere): pt_sphere_options_defaults, pt_sphere_locate */

/* ---- probe */

/* The live probe: per frame, track the tag, pose, locate and refine the sphere, check the
 * frame, unwrap it with that pose and blend it into the world map (half-life in frames,
 * refreshed when a large change persists). A frame that fails a check leaves the map as it
 * was; the result says why (pt_probe_state), how old the map is and how sure it is. */
typedef struct pt_probe pt_probe;

typedef enum pt_probe_state {
    PT_PROBE_TRACKING = 0,                  /* the frame went into the map */
    PT_PROBE_MARKER_LOST = 1,
    PT_PROBE_MARKER_PARTIAL = 2,            /* the tag is partly hidden or cut by the frame's edge */
    PT_PROBE_SPHERE_PARTLY_OUT_OF_FRAME = 3,
    PT_PROBE_SPHERE_OUT_OF_FRAME = 4,
    PT_PROBE_SPHERE_HIDDEN = 5,             /* the ball does not look like the map: held back */
    PT_PROBE_BLURRED = 6,
    PT_PROBE_TOO_DARK = 7,
    PT_PROBE_TOO_BRIGHT = 8,
    PT_PROBE_SPHERE_MISPLACED = 9           /* the ball's rim contradicts where the rig puts it: refused */
} pt_probe_state;

/* "tracking", "marker_lost", ... (the names frames.jsonl uses). Static, never NULL. */
PT_API const char* pt_probe_state_name(pt_probe_state state);

typedef struct pt_probe_options {
    uint32_t struct_size;
    int32_t env_height;            /* rows of the world map (width 2 x height); 128 */
    pt_response response;          /* of the frames' codes; sRGB */
    double min_cos_incidence;      /* unwrap: more grazing texels get no confidence; 0.1 */
    int32_t threads;               /* unwrap threads, 0: all cores; 1 */
    double half_life_frames;       /* a texel's weight halves in this many good frames; 8 */
    double refresh_median_change;  /* large change: median relative luminance change; 0.35 */
    double refresh_energy_change;  /* ... or relative energy change; 0.5 */
    int32_t refresh_frames;        /* agreeing changed frames before the history is dropped; 3 */
    double max_edge_width_px;      /* tag edge 10-90 % width above this: blurred; 3 */
    double max_dark_fraction;      /* stricter than min_usable_fraction: sphere pixels <= dark_code
                                      above this fraction: too dark; 1 (off) */
    int32_t dark_code;             /* 16 */
    double max_bright_fraction;    /* stricter: sphere pixels >= bright_code above this fraction:
                                      too bright; 1 (off) */
    int32_t bright_code;           /* 250 */
    double min_pattern_match;      /* tag not found but this much of its pattern shows: partial; 0.75 */
    int32_t refine_sphere;         /* fit the sphere's edge each frame; 1 */
    /* Appended (see "probe lighting, response and exposure cycles" at the end). */
    const char* response_path;     /* response.json (pt_hdr_calibrate_response's, or a parametric
                                      {"kind": ...}): replaces `response`; read at create; NULL */
    int32_t check_exposure;        /* the too dark / too bright checks; 0 for an exposure cycle; 1 */
    int32_t hdr_weighting;         /* per channel hat of the codes in the map's blend; 1 */
    int32_t lighting;              /* SH9, lights and their ids after each update; 1 */
    int32_t light_method;          /* a pt_light_method; PT_LIGHT_METHOD_ADAPTIVE (2) */
    int32_t bracket_hold_frames;   /* N > 0: a frame whose tag is not found, shorter (exposure x
                                      gain) than the last tracked one and at most N frames after
                                      it, is unwrapped with that frame's pose and sphere (the tag
                                      does not read in a bracket's short exposures; a moving camera
                                      ghosts by its motion over N frames); 0: the recognised
                                      bracket's length - 1 */
    /* Appended: brackets and exposure control (see "probe brackets and exposure control"). */
    int32_t bracket;               /* a pt_probe_bracket; PT_PROBE_BRACKET_AUTO (0) */
    double min_usable_fraction;    /* a frame is too dark / too bright only when fewer of the
                                      sphere's pixels than this are in range (dark_code < max
                                      channel < bright_code); in a bracket, when none is; 0.02 */
    int32_t auto_exposure;         /* propose pt_probe_result.next_exposure_s from the sphere's
                                      pixels (pt_source_set_exposure applies it); 0 */
} pt_probe_options;

PT_API void pt_probe_options_defaults(pt_probe_options* options);

typedef struct pt_probe_timings {
    double track_ms, pose_ms, sphere_ms, checks_ms, unwrap_ms, accumulate_ms, total_ms;
    double lighting_ms;            /* appended: SH9, lights, tracker (0 when no update) */
} pt_probe_timings;

typedef struct pt_probe_result {
    uint32_t struct_size;
    int64_t index;                 /* frames processed before this one */
    double timestamp_s;
    pt_probe_state state;
    int32_t updated;               /* the map took this frame */
    int32_t refreshed;             /* ... and dropped its history for it */
    int32_t pose_valid;            /* pose and sphere below are this frame's (else zero) */
    pt_pose pose;                  /* T_cm of this frame */
    double sphere_center_px[2];    /* projection of the sphere's centre, pixels */
    double sphere_radius_px;       /* equivalent radius of its silhouette, pixels */
    double sphere_center_c_m[3];   /* refined centre in the camera frame, metres */
    int32_t sphere_refined;
    int64_t age_frames;            /* frames since the last update, -1 before the first */
    double age_s;                  /* seconds since the last update */
    double confidence;             /* map coverage x 0.5^(age / half-life), [0, 1] */
    double pattern_match, dark_fraction, bright_fraction, edge_width_px; /* the checks' measures */
    double median_change, energy_change; /* of this frame's unwrap against the map */
    pt_probe_timings timings;
    int32_t pose_held;             /* appended: pose and sphere carried from a tracked frame of a
                                      longer exposure (bracket) */
    /* Appended: brackets and exposure control. */
    int32_t deferred;              /* tag not read: the frame is kept for its bracket's tracked
                                      member (merged when it comes, or by pt_probe_flush) */
    int32_t deferred_merged;       /* kept frames merged with this frame's pose */
    int32_t bracket;               /* a bracket is recognised from the exposures (or forced) */
    int32_t bracket_length;        /* its distinct exposures; 1 without */
    int32_t ball_median_code;      /* median max-channel code of the sphere's pixels; 0: not located */
    double next_exposure_s;        /* auto_exposure: the exposure proposed for the next frame; 0: none */
    /* Appended: the map's own change signal (frames.jsonl's map_change, map_changing). */
    double map_change;             /* share of the compared map where this frame's unwrap disagrees beyond its noise; 0: none compared */
    int32_t map_changing;          /* the changed part is a change of the scene (>= 0.006 sr): its texels forgot their history,
                                      the confidence is scaled by 0.25 for this frame */
} pt_probe_result;

/* `camera` and `rig` are copied; `options` may be NULL (defaults). The tag is tracked with
 * the rig's family and id. One probe per video stream; not thread-safe. */
PT_API pt_status pt_probe_create(const pt_camera* camera, const pt_rig* rig,
                                 const pt_probe_options* options, pt_probe** out);
PT_API void pt_probe_destroy(pt_probe* probe);
/* One frame: 8-bit RGB of the camera's size, captured at timestamp_s with exposure_s
 * (seconds; 0: unknown, taken as 1) and gain (1: unity). A failed check is not an error:
 * see out->state. `out->struct_size` must be set. */
PT_API pt_status pt_probe_process(pt_probe* probe, const pt_image* frame, double timestamp_s,
                                  double exposure_s, double gain, pt_probe_result* out);
/* Copies of the world map (float RGB, linear radiance, 0 where never seen) and its
 * confidence (float, 1 channel, [0, 1]); the caller owns them. */
PT_API pt_status pt_probe_environment(const pt_probe* probe, pt_image** env_out);
PT_API pt_status pt_probe_confidence(const pt_probe* probe, pt_image** confidence_out);
/* The paper's view-space sphere map (size x size, float RGB) from the last good camera
 * direction, filled from the world map. PT_ERROR_NOT_FOUND before the first good frame. */
PT_API pt_status pt_probe_sphere_map(const pt_probe* probe, int32_t size, pt_image** map_out);
/* Drops the map and the last good state (the tracker keeps running). */
PT_API pt_status pt_probe_reset(pt_probe* probe);

/* Frame sources: "camera:N" (V4L2), "studio:<HDRI name or .exr path>[?point-light=X,Y,Z,R,L&...]"
 * (the synthetic studio filmed along an orbit, with near-field lamps), a folder holding
 * frames.json, or a video file. */
typedef struct pt_source pt_source;

typedef struct pt_source_options {
    uint32_t struct_size;
    double exposure_s;             /* camera: > 0 sets it with auto exposure off; studio: > 0
                                      films at it (without a cycle); video: what the frames
                                      report (0: unknown) */
    double gain;                   /* camera: >= 0 sets it (driver units); -1 */
    int32_t width, height;         /* camera: requested size, 0: the driver's */
    double fps;                    /* camera: requested rate; studio: timestamps; 30 */
    const pt_camera* studio_camera; /* studio: the camera filming (copied); NULL: 640x480, 60 deg */
    pt_rig studio_rig;             /* studio: the rig filmed */
    int32_t studio_frame_count;    /* studio: frames along the orbit; 12 */
    int32_t studio_loop;           /* studio: run the orbit back and forth without end; 0 */
    int32_t threaded;              /* capture on its own thread; live sources then keep only
                                      the newest frame when the reader lags; 1 */
    /* Appended: an exposure cycle (seconds, `exposure_cycle_count` of them, copied at open).
     * camera: auto exposure off, CAP_PROP_EXPOSURE stepped before each frame (drivers that
     * apply it a frame late mislabel frames); studio: frame i at exposure i mod count.
     * NULL / 0: none. */
    const double* exposure_cycle_s;
    int32_t exposure_cycle_count;
    /* Appended: studio: film the idealised world (StudioOptions::ideal(): no table in the
     * mirror, no support, no camera body, a perfect lens, no drift, no blur); 0: realistic. */
    int32_t studio_ideal;
    /* Appended: studio: the rig's second ball, filmed beside studio_rig's on its own post
     * (present = 0, the default: one ball). Near-field lamps come with the spec:
     * "studio:<HDRI>?point-light=X,Y,Z,R,L" (docs/formats.md, "The studio source"). */
    pt_second_sphere studio_second_sphere;
} pt_source_options;

PT_API void pt_source_options_defaults(pt_source_options* options);

typedef struct pt_frame_info {
    uint32_t struct_size;
    int64_t index;                 /* capture order; gaps are dropped frames */
    double timestamp_s, exposure_s, gain;
    int32_t has_truth;             /* the studio (or truth/poses.json) knows the pose */
    pt_pose truth_T_cm;
} pt_frame_info;

/* `options` may be NULL. PT_ERROR_NOT_FOUND for a missing device, file or HDRI. */
PT_API pt_status pt_source_open(const char* spec, const pt_source_options* options, pt_source** out);
/* The next frame (8-bit RGB, caller owns). At the end of a finite source: PT_OK with
 * *frame_out = NULL. `info` may be NULL. Blocks until a frame is there. */
PT_API pt_status pt_source_read(pt_source* source, pt_image** frame_out, pt_frame_info* info);
/* The response curve the source declares (frames.json, the studio); *known = 0 if none. */
PT_API pt_status pt_source_response(const pt_source* source, pt_response* out, int32_t* known);
/* Frames overwritten unread so far (threaded live sources; else 0). */
PT_API pt_status pt_source_dropped(const pt_source* source, int64_t* out);
PT_API void pt_source_close(pt_source* source);

/* ---- probe brackets and exposure control */

/* Frames of different exposures (a bracket, cycled live or recorded in a folder or a video)
 * are merged in direction space. PT_PROBE_BRACKET_AUTO recognises a bracket from the frames'
 * exposures (exposure x gain spread over more than 1/3 stop among the last 16 frames; its
 * length is their number of distinct exposures); ON forces it, OFF never. In a bracket, a
 * frame whose tag does not read and that is shorter than a tracked frame within the bracket's
 * length takes that frame's pose: carried on at the camera's velocity (held still for a static
 * camera), or, before that velocity is known, kept (pt_probe_result.deferred) and merged with
 * the pose of the bracket's tracked member when it comes. */
typedef enum pt_probe_bracket {
    PT_PROBE_BRACKET_AUTO = 0,
    PT_PROBE_BRACKET_ON = 1,
    PT_PROBE_BRACKET_OFF = 2
} pt_probe_bracket;

/* The end of a recording: frames still kept for a bracket's tracked member are merged with the
 * last tracked pose. `merged_out` (may be NULL) gets how many went into the map. */
PT_API pt_status pt_probe_flush(pt_probe* probe, int32_t* merged_out);
/* Sets the exposure (seconds) of the source's next frames, as a camera's: camera:N (auto
 * exposure off, CAP_PROP_EXPOSURE) and the studio (replaces its exposure cycle). The next frame
 * read may still carry the old exposure (a threaded source has one captured ahead); frames
 * report what they were taken at. *applied = 0 where the source cannot (folders, videos). */
PT_API pt_status pt_source_set_exposure(pt_source* source, double exposure_s, int32_t* applied);


/* ---- lighting */

/* Light sources of an environment map (docs/formats.md#lightingjson for the meaning of each
 * field). */
typedef enum pt_light_method {
    PT_LIGHT_METHOD_PAPER = 0,      /* max-filter downscale, threshold, connected clusters */
    PT_LIGHT_METHOD_MEDIAN_CUT = 1, /* Debevec's median cut: 2^median_cut_levels regions */
    PT_LIGHT_METHOD_ADAPTIVE = 2    /* lights while each explains min_share of the energy
                                       above the SH9 ambient (default) */
} pt_light_method;

typedef struct pt_light {
    int32_t id;                /* stable id from a tracker; -1 from a single extraction */
    double direction[3];       /* unit vector in M toward the light */
    double rgb[3];             /* irradiance it gives a surface facing it (radiance x sr) */
    double solid_angle_sr;     /* texels it took from the map */
    double angular_radius_deg; /* of a disc of that solid angle (shadow softness) */
    double confidence;         /* [0,1] */
    int32_t clipped;           /* nonzero: one of its texels clipped, rgb is a lower bound */
} pt_light;

typedef struct pt_light_options {
    uint32_t struct_size;
    pt_light_method method;
    int32_t max_lights;        /* 0..256 */
    int32_t paper_height;      /* rows of the paper's max-filtered map */
    double paper_threshold;    /* (0,1], fraction of its brightest texel */
    int32_t median_cut_levels; /* 0..10 */
    double min_share;          /* (0,1], adaptive stopping share */
    double region_fraction;    /* adaptive: region = texels >= this x the peak ... */
    double max_radius_deg;     /* ... within this angle of it */
    double clip_threshold;     /* luminance at or above which a texel counts as clipped; 0 off */
} pt_light_options;

PT_API void pt_light_options_defaults(pt_light_options* options);
/* Extracts lights from `env` (float RGB equirect, width 2 x height). `clip_mask` (1 channel,
 * U8 or F32, same size, nonzero = clipped) and `weights` (1 channel F32 confidence in [0,1])
 * may be NULL. Writes up to `capacity` lights, brightest first, to `lights_out` and their
 * number to `count_out`; more lights than capacity is PT_ERROR_BUFFER_TOO_SMALL (at most
 * max_lights are returned, so capacity >= max_lights always suffices; median cut's regions
 * beyond max_lights go back into the ambient). `ambient_sh9_out` (may be NULL) receives the
 * SH9 of the map with the lights removed, layout of pt_sh9_project. Reentrant. */
PT_API pt_status pt_extract_lights(const pt_image* env, const pt_image* clip_mask, const pt_image* weights,
                                   const pt_light_options* options, pt_light* lights_out, size_t capacity,
                                   size_t* count_out, double ambient_sh9_out[27]);

/* Stable light ids over frames: matching by angle, smoothing, hysteresis. */
typedef struct pt_light_tracker pt_light_tracker;
typedef struct pt_light_tracker_options {
    uint32_t struct_size;
    double match_deg;      /* a detection this close to a light continues it */
    double smoothing;      /* (0,1], weight of the new detection */
    int32_t appear_frames; /* detections in a row before a light is reported */
    int32_t vanish_frames; /* misses in a row before a reported light is dropped */
} pt_light_tracker_options;

PT_API void pt_light_tracker_options_defaults(pt_light_tracker_options* options);
PT_API pt_status pt_light_tracker_create(const pt_light_tracker_options* options, pt_light_tracker** out);
PT_API void pt_light_tracker_destroy(pt_light_tracker* tracker);
/* Feeds one frame's detections (`count` may be 0, then `detections` may be NULL); writes the
 * reported lights with their ids to `lights_out` (capacity as for pt_extract_lights). */
PT_API pt_status pt_light_tracker_update(pt_light_tracker* tracker, const pt_light* detections, size_t count,
                                         pt_light* lights_out, size_t capacity, size_t* count_out);
/* no managed binding (the probe's lights come tracked, with stable ids, from pt_probe_lighting and pt_snapshot_lights): pt_light_tracker_options_defaults, pt_light_tracker_create, pt_light_tracker_destroy, pt_light_tracker_update */

/* Writes DIR/lighting.json (docs/formats.md#lightingjson): `sh9` and `ambient_sh9` as from
 * pt_sh9_project, the lights sorted by luminance, and the ARCore/WebXR layout. */
PT_API pt_status pt_lighting_write_json(const char* path, const double sh9[27], const double ambient_sh9[27],
                                        const pt_light* lights, size_t count);
/* Appends the same object plus "timestamp_s" as one line to a JSON Lines history (such as
 * DIR/frames.jsonl); the file is created if missing. */
PT_API pt_status pt_lighting_append_jsonl(const char* path, double timestamp_s, const double sh9[27],
                                          const double ambient_sh9[27], const pt_light* lights, size_t count);
/* The ARCore/WebXR layout: the ambient's 27 SH floats in the y-up frame (x, z_M, -y_M), and
 * the main light's direction in that frame and rgb (0 if `main_light` is NULL). */
PT_API pt_status pt_lighting_ar_estimate(const double ambient_sh9[27], const pt_light* main_light,
                                         float sh_out[27], double direction_out[3], double intensity_out[3]);
/* no managed binding (.NET writes the probe's lighting through pt_probe_write_lighting_json, the history through pt_live_options.frames_jsonl_path): pt_lighting_write_json, pt_lighting_append_jsonl, pt_lighting_ar_estimate */

/* Irradiance map (float RGB, `height` rows) of `env` from SH of `order` (0..8). */
PT_API pt_status pt_irradiance_map(const pt_image* env, int32_t order, int32_t height, pt_image** out);

/* A glossy prefiltered chain: one level per lobe, each an equirect map at its own
 * resolution (low for wide lobes). The tables are built once here; apply is the per-frame
 * cost. The handle is read-only after creation: apply may run on several threads. */
typedef enum pt_lobe_kind {
    PT_LOBE_PHONG = 0, /* parameter: shininess n >= 0, normalised cos^n around R */
    PT_LOBE_GGX = 1    /* parameter: roughness in (0,1], split-sum prefiltered radiance */
} pt_lobe_kind;
typedef struct pt_prefilter_chain pt_prefilter_chain;
/* env_height: rows of the maps it will filter (a power of two >= 4). */
PT_API pt_status pt_prefilter_chain_create(int32_t env_height, pt_lobe_kind kind, const double* parameters,
                                           size_t count, pt_prefilter_chain** out);
PT_API void pt_prefilter_chain_destroy(pt_prefilter_chain* chain);
/* Rows of level i (width 2 x rows). */
PT_API pt_status pt_prefilter_chain_level_height(const pt_prefilter_chain* chain, size_t level, int32_t* height_out);
/* Filters `env` into `count` new images (caller destroys each); `count` must equal the
 * chain's number of lobes. */
PT_API pt_status pt_prefilter_chain_apply(const pt_prefilter_chain* chain, const pt_image* env,
                                          pt_image** levels_out, size_t count);


/* ---------------------------------------------------------------- calibration */

/* Camera intrinsics from chessboard or AprilTag-grid photos: chessboard corners with OpenCV's
 * sector-based detector (sub-pixel), AprilTag-grid corners with libapriltag, the solve with mrcal (mrcal_optimize, outlier rejection), OpenCV's
 * calibrateCamera on the same corners as the baseline. */
typedef struct pt_calibrate_camera_options {
    uint32_t struct_size;
    const char* lensmodel;   /* "auto" or an mrcal name (LENSMODEL_PINHOLE, _OPENCV4, _OPENCV5,
                                _OPENCV8, _SPLINED_STEREOGRAPHIC_order=3_Nx=.._Ny=.._fov_x_deg=..);
                                NULL: "LENSMODEL_OPENCV5". Copied during the call. */
    int32_t reject_outliers; /* nonzero: mrcal's outlier rejection (default 1) */
    int32_t folds;           /* cross-validation folds of "auto" (default 4) */
    double auto_tolerance;   /* "auto" keeps the simplest model within this fraction of the best
                                held-out RMS (default 0.05) */
    int32_t opencv_baseline; /* nonzero: also run cv::calibrateCamera (default 1) */
} pt_calibrate_camera_options;

typedef struct pt_calibrate_camera_result {
    uint32_t struct_size;
    char lensmodel[PT_LENSMODEL_NAME_CAPACITY]; /* the model solved (chosen, with "auto") */
    int32_t views_used, views_rejected;
    int32_t points, outliers;
    double rms_px;           /* sqrt(mean squared 2D reprojection error) over inlier points */
    double rms_all_px;       /* the same over all points (OpenCV's definition, comparable) */
    double opencv_rms_px;    /* cv::calibrateCamera's RMS on the same corners, < 0 if not run */
    double time_s, opencv_time_s;
    double center_sigma_px;  /* projection uncertainty (1-sigma) at the image centre */
    double opencv_inliers_rms_px; /* cv::calibrateCamera refitted on only mrcal's inlier corners:
                                     compare with rms_px; < 0 if not run */
} pt_calibrate_camera_result;

PT_API void pt_calibrate_camera_options_defaults(pt_calibrate_camera_options* options);
/* Calibrates from `image_count` 8-bit images (paths, UTF-8). `board` is
 * "chessboard:COLSxROWS:SQUARE_M" (inner corners, metres) or "apriltag:COLSxROWS:TAG_M[:FAMILY]"
 * (tags across and down, black-square edge in metres, gap = edge, tag36h11 by default; see
 * docs/formats.md). Images without the whole chessboard, or with fewer than half of the
 * grid's tags, are skipped and listed, with the reason, in the report; fewer than 3 usable images is
 * PT_ERROR_NOT_FOUND. Writes the mrcal .cameramodel to `camera_out_path` and, unless NULL,
 * report.json to `report_path` (docs/formats.md; every seen corner's residual included, from
 * which the host draws its plots). `result_out` may be NULL. */
PT_API pt_status pt_calibrate_camera(const char* const* image_paths, size_t image_count,
                                     const char* board, const pt_calibrate_camera_options* options,
                                     const char* camera_out_path, const char* report_path,
                                     pt_progress_fn progress, void* progress_user,
                                     pt_calibrate_camera_result* result_out);

/* The sphere's centre in M and its radius from photos of the tag and the sphere from several
 * directions (a Ceres problem over the sphere and every view's marker pose; tag corners and
 * silhouette edge points as observations, Huber loss). */
typedef struct pt_calibrate_sphere_options {
    uint32_t struct_size;
    double radius_m;        /* > 0: the radius is known and kept; 0: solved (default) */
    double loss_px;         /* Huber scale, pixels (default 1) */
    int32_t min_views;      /* refuse fewer views (default 3) */
    double min_spread_deg;  /* refuse views whose directions to the sphere span less (default 20) */
    double min_radius_px;   /* refuse views where the sphere is smaller (default 15) */
    int32_t holdout_every;  /* > 0: every n-th usable view is left out and validates (default 0) */
    double guess_tolerance_m; /* appended: how far the nominal centre may be off; the rim is searched that far (default 0.025) */
} pt_calibrate_sphere_options;

#define PT_SPHERE_REJECTED_CAPACITY 1024

typedef struct pt_calibrate_sphere_result {
    uint32_t struct_size;
    double center_m[3], radius_m;
    double center_sigma_mm[3], radius_sigma_mm; /* 1-sigma; radius 0 when it was given */
    double tag_rms_px, edge_rms_px;
    double heldout_edge_rms_px;                 /* < 0: no view held out */
    double spread_deg, time_s;
    int32_t views_used, views_rejected;
    /* appended: why each rejected image was not used, "file: why" lines joined by '\n',
     * truncated to fit (report.json lists them all); NUL-terminated */
    char rejected[PT_SPHERE_REJECTED_CAPACITY];
} pt_calibrate_sphere_result;

PT_API void pt_calibrate_sphere_options_defaults(pt_calibrate_sphere_options* options);
/* `nominal` gives the tag (family, id, size) and a rough sphere to search the silhouette
 * around (a hand guess within options.guess_tolerance_m, 2.5 cm by default). Images where the
 * tag is not found or the rim cannot be measured are skipped, saying why (result.rejected and
 * the report). Data that cannot determine the sphere (too few
 * views, too little spread, sphere too small) is PT_ERROR_INVALID_ARGUMENT with a message
 * saying what to capture. `rig_out` receives `nominal` with the sphere's centre and radius
 * replaced; `report_path` and `result_out` may be NULL. With a report, outline_<image>.png
 * beside it draws the solved outline over each photo. */
PT_API pt_status pt_calibrate_sphere(const char* const* image_paths, size_t image_count,
                                     const pt_camera* camera, const pt_rig* nominal,
                                     const pt_calibrate_sphere_options* options,
                                     const char* report_path, pt_progress_fn progress,
                                     void* progress_user, pt_rig* rig_out,
                                     pt_calibrate_sphere_result* result_out);

/* ---- two spheres: calibration (the second ball: pt_second_sphere above) */
/* Both balls of a two-sphere rig from the same photos: each calibrated as pt_calibrate_sphere
 * calibrates one (its own refusals and 1-sigma), on the photos where both balls' rims were
 * measured (a photo one ball cannot use is left out for the other, saying so in its rejected
 * lines). `nominal_second` (present) is the second ball roughly where it is; `options` applies
 * to both except the radius: `second_radius_m` > 0 is the second ball's known radius, 0 solved.
 * `report_path` / `second_report_path` (may be NULL) get each ball's report.json and outline
 * plots. Data that cannot determine either ball is PT_ERROR_INVALID_ARGUMENT naming the ball
 * ("second sphere: ..."). `rig_out` gets `nominal` with the first sphere solved, `second_out`
 * the second ball solved (its reflectance and fresnel kept); `*_result_out` may be NULL. */
PT_API pt_status pt_calibrate_two_spheres(const char* const* image_paths, size_t image_count,
                                          const pt_camera* camera, const pt_rig* nominal,
                                          const pt_second_sphere* nominal_second,
                                          const pt_calibrate_sphere_options* options, double second_radius_m,
                                          const char* report_path, const char* second_report_path,
                                          pt_progress_fn progress, void* progress_user,
                                          pt_rig* rig_out, pt_second_sphere* second_out,
                                          pt_calibrate_sphere_result* result_out,
                                          pt_calibrate_sphere_result* second_result_out);

/* Printable targets at exact size into `out_dir` (created if missing): chessboard.svg and
 * chessboard_<dpi>dpi.png for `board` ("chessboard:COLSxROWS:SQUARE_M"), or apriltag_grid.svg
 * and apriltag_grid_<dpi>dpi.png ("apriltag:COLSxROWS:TAG_M[:FAMILY]"), marker.svg and
 * marker_<dpi>dpi.png with the rig's tag (libapriltag's image, white border included) and the
 * sphere's footprint on the table. SVG sizes are in millimetres; print at 100%. */
PT_API pt_status pt_write_targets(const char* out_dir, const char* board, const pt_rig* rig, double dpi);

/* Synthetic board views with known truth: to try the calibration without a camera, and for
 * tests. `board` is a chessboard or AprilTag-grid spec as for pt_calibrate_camera; the board
 * frame B is docs/formats.md#chessboard-spec (corner (row i, column j) at (j s, i s, 0)).
 * Both are pure functions of their inputs (any thread). */

/* `count` poses T_cb (x_c = R x_b + t) that tilt the board by up to `max_tilt_deg` (0: 45)
 * about both axes and spread it over the image, the whole board with a one-square margin in
 * view. Deterministic for `seed`. `poses_out` holds `capacity` >= `count` poses. */
PT_API pt_status pt_board_poses(const pt_camera* camera, const char* board, int32_t count, uint64_t seed,
                                double max_tilt_deg, pt_pose* poses_out, size_t capacity);
/* The board as the camera films it at T_cb: an 8-bit one-channel image, the board on mid-grey
 * with a white margin, `supersampling`^2 exact rays a pixel (1..8), Gaussian noise of
 * `noise_codes` codes (seeded). The caller destroys `image_out`. */
PT_API pt_status pt_board_render(const pt_camera* camera, const char* board, const pt_pose* T_cb,
                                 int32_t supersampling, double noise_codes, uint64_t seed, pt_image** image_out);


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
    /* Appended: with `poses` NULL, the poses came from the rig's tag. */
    int32_t poses_from_tag;      /* nonzero: poses tracked from the tag (poses was NULL) */
    int32_t tag_tracked_frames;  /* ... frames whose own tag read (the others took a carried pose) */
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
 * and `report` may be NULL. `poses` NULL (pose_count 0): each frame's pose from the rig's tag,
 * tracked as pt_probe tracks it; frames where it does not read (a bracket's short exposures)
 * take the pose interpolated between the tracked frames on either side (the nearest one's
 * beyond the ends); PT_ERROR_NOT_FOUND when the tag reads in no frame. */
PT_API pt_status pt_hdr_merge_directions(const char* frames_dir, const char* response_path, const pt_camera* camera,
                                         const pt_rig* rig, const pt_pose* poses, size_t pose_count,
                                         const pt_hdr_direction_merge_options* options, const char* env_out,
                                         const char* confidence_out, pt_hdr_direction_merge_report* report);

/* ---- ball: mirror-ball photographs without a tag */

/* Photos of a mirror ball (JPEG, PNG, 8/16-bit TIFF; a bracket, hand-held or cut by hand) to
 * an environment map in the camera's frame W (docs/conventions.md#environment-frame-w): +y
 * along the ray to the ball's centre, +z the image's up, +x its right. Outputs in out_dir:
 * env.exr, env.hdr, angular.exr, confidence.exr, lighting.json, ball.json, overlay_*.png,
 * preview.png (docs/formats.md#ball-outputs). */

#define PT_BALL_TEXT_CAPACITY 192

typedef struct pt_ball_options {
    uint32_t struct_size;
    const double* exposures_s; /* one per image (front set, then back set); NULL: EXIF's */
    size_t exposure_count;
    const double* circles;     /* CX,CY,R triples in pixels: none, one for all, or one per image */
    size_t circle_count;       /* triples */
    const char* camera_path;   /* .cameramodel of full frames; NULL: none */
    double fov_deg;            /* horizontal field of view of a pinhole; 0: not given */
    const char* response;      /* NULL or "": auto; "srgb", "linear", "gamma:G", "recover", or a response.json */
    double rotate_deg;         /* turn of W about +z (from +x toward +y), degrees */
    double up[3];              /* the direction of W that is up (becomes +z); default 0,0,1 */
    int32_t env_height;        /* rows of env.exr (width 2 x), default 256 */
    double reflectance;        /* the ball's, the map is divided by it; default 0.8 */
    int32_t threads;           /* 0: all cores */
} pt_ball_options;

typedef struct pt_ball_image_report {
    int32_t set;               /* 0 front (images), 1 back (back_images) */
    int32_t width, height;
    int32_t used;              /* nonzero: merged into the map */
    double centre_px[2];       /* centre of the imaged outline, (0,0) the top-left pixel's centre */
    double radius_px;          /* equivalent radius (sqrt of the semi-axes' product) */
    double rim_rms_px;
    int32_t rim_edges, rim_inliers;
    double exposure_s, gain;
    double angular_radius_deg; /* with a camera; 0 for the far camera */
    char camera[64];           /* "camera model", "fov ...", "exif 35mm focal", "far camera" */
    char exposure_source[32];  /* "exif", "--exposure-s", "assumed 1 s" */
    char why[PT_BALL_TEXT_CAPACITY]; /* when not used */
} pt_ball_image_report;

typedef struct pt_ball_report {
    uint32_t struct_size;
    int32_t image_count;
    int32_t perspective;        /* 1 every used image perspective, 0 far camera, 2 mixed */
    char mapping[96];
    char response_source[128];
    char blind_spot[PT_BALL_TEXT_CAPACITY];
    double coverage;            /* fraction of the sphere of directions seen */
    int64_t clipped_texels;     /* clipped at every exposure: their radiance is a lower bound */
    double clipped_solid_angle_sr;
    int32_t back_used;          /* nonzero: the second set filled the blind spot */
    double back_rotation[9];    /* row-major, x_W = Q x_W(back) */
    double back_alignment_residual; /* RMS log-luminance difference on the overlap */
    double dominant_direction[3];   /* the brightest light's, W */
    int32_t light_count;
} pt_ball_report;

PT_API void pt_ball_options_defaults(pt_ball_options* options);
/* Runs the whole job. `back_images` (may be NULL with back_count 0) is a second set from
 * another side of the same ball: aligned to the first by rotation on their overlap, it fills
 * the blind spot. `image_reports` (may be NULL) gets one entry per image, front then back, and
 * needs image_count + back_count of capacity. `progress` may be NULL. PT_ERROR_NOT_FOUND when
 * no image of a set shows a ball; an unreadable file names itself (PT_ERROR_IO / FORMAT). */
PT_API pt_status pt_ball_process(const char* const* images, size_t image_count, const char* const* back_images,
                                 size_t back_count, const pt_ball_options* options, const char* out_dir,
                                 pt_progress_fn progress, void* user, pt_ball_report* report,
                                 pt_ball_image_report* image_reports, size_t image_report_capacity);

/* ---- probe lighting, response and exposure cycles */

/* The probe's newest lighting, as DIR/lighting.json has it (docs/formats.md#lightingjson):
 * after each frame that went into the map, the map's SH9 (texels weighted by confidence,
 * layout of pt_sh9_project, marker frame M), its lights (pt_probe_options.light_method,
 * weighted by confidence, clipped where the map holds only clipped samples) through a light
 * tracker (stable ids, brightest first), and the SH9 of the ambient (lights removed).
 * Writes up to `capacity` lights and their number to `count_out` (more than capacity:
 * PT_ERROR_BUFFER_TOO_SMALL with the number needed in *count_out; 16 always suffices with
 * the default 8 lights). `lights_out` may be NULL when capacity is 0; `sh9_out` and
 * `ambient_sh9_out` may be NULL. PT_ERROR_NOT_FOUND before the first update (or with
 * lighting off). Not thread-safe with pt_probe_process on the same probe. */
PT_API pt_status pt_probe_lighting(const pt_probe* probe, pt_light* lights_out, size_t capacity, size_t* count_out,
                                   double sh9_out[27], double ambient_sh9_out[27]);
/* Writes that lighting to `path` as lighting.json (the format of pt_lighting_write_json).
 * PT_ERROR_NOT_FOUND before the first update. */
PT_API pt_status pt_probe_write_lighting_json(const pt_probe* probe, const char* path);
/* Appends it as one line plus "timestamp_s" to a JSON Lines file (pt_lighting_append_jsonl). */
PT_API pt_status pt_probe_append_lighting_jsonl(const pt_probe* probe, const char* path, double timestamp_s);
/* no managed binding (frames.jsonl, which holds the same lighting per frame, comes from pt_live_options.frames_jsonl_path): pt_probe_append_lighting_jsonl */

/* ---- two spheres: the probe (the second ball: pt_second_sphere above) */
/* Gives the probe's rig the second ball (present = 0 removes it), before its first frame
 * (PT_ERROR_INVALID_ARGUMENT after). The probe then keeps a map of each ball from the same
 * frames and poses, and its lighting gains each light's near-field evidence. */
PT_API pt_status pt_probe_set_second_sphere(pt_probe* probe, const pt_second_sphere* second);

typedef enum pt_light_model {
    PT_LIGHT_UNPAIRED = 0,    /* one ball, or no light of the second ball paired with it */
    PT_LIGHT_DIRECTIONAL = 1, /* paired; its parallax is not significant (a sun, a far window) */
    PT_LIGHT_POINT = 2        /* paired; parallax > 3 sigma and the rays meet ahead: a position */
} pt_light_model;
typedef struct pt_light_near_field {
    int32_t id;                 /* the pt_light's id */
    int32_t model;              /* pt_light_model */
    double parallax_deg;        /* the evidence: angle between the balls' directions (> 0 converging) */
    double parallax_sigma_deg;  /* its 1-sigma */
    double position_m[3];       /* PT_LIGHT_POINT: position in M, else 0 */
    double position_sigma_m[3]; /* its 1-sigma per axis of M */
} pt_light_near_field;
/* The near-field evidence of the probe's lights, in the order pt_probe_lighting gives them
 * (capacity and errors as there). */
PT_API pt_status pt_probe_lights_near_field(const pt_probe* probe, pt_light_near_field* out, size_t capacity,
                                            size_t* count_out);

/* ---- mirror reflectance */

/* The sphere's RGB reflectance from the tag's own reflection: the tag's white border seen
 * directly and in the mirror (docs/formats.md#reflectance-reportjson). Capture views with the
 * camera low over the tag, close to the sphere, so that the tag's reflection is large in it. */
typedef struct pt_calibrate_reflectance_options {
    uint32_t struct_size;
    int32_t low_code;   /* codes <= low_code are near-black: not used (default 5) */
    int32_t high_code;  /* codes >= high_code are clipped: not used (default 250) */
    int32_t min_pixels; /* fewer border pixels directly or in the mirror is refused (default 20) */
} pt_calibrate_reflectance_options;

typedef struct pt_calibrate_reflectance_result {
    uint32_t struct_size;
    double reflectance[3];        /* linear RGB, mirror / direct, border cell by cell */
    double direct_rgb[3];         /* mean radiance of the border seen directly (cells weighted as the mirror saw them) */
    double mirror_rgb[3];         /* mean radiance of the border in the mirror */
    int32_t direct_pixels, mirror_pixels; /* pixels used, over all views */
    int32_t cells;                /* border cells seen both ways */
    int32_t views_used;           /* frames whose tag was found */
    int32_t views_rejected;       /* frames skipped (listed with the reason in the report) */
    int32_t views_measured;       /* views with >= min_pixels in the mirror alone */
    double view_spread[3];        /* max - min of those views' own values; -1 with fewer than 2 */
    double time_s;
    pt_hdr_response_source response_source;
} pt_calibrate_reflectance_result;

PT_API void pt_calibrate_reflectance_options_defaults(pt_calibrate_reflectance_options* options);
/* Measures the reflectance from the frames folder `frames_dir` (frames.json and its 8-bit RGB
 * frames, docs/formats.md#framesjson): each frame's pose from the rig's tag (libapriltag, as
 * pt_calibrate_sphere), linearised with `response_path` (may be NULL: frames.json's response,
 * else sRGB) and frames.json's exposure and gain. The rig's sphere (centre, radius) must be
 * calibrated already. Frames without the tag are skipped; none with it, or too few border
 * pixels, is PT_ERROR_NOT_FOUND with a message saying what to capture. `rig_out` receives `rig`
 * with sphere_reflectance replaced. `options`, `report_path` (report.json), `progress` and
 * `result_out` may be NULL. Thread-safe (no shared state). */
PT_API pt_status pt_calibrate_reflectance(const char* frames_dir, const char* response_path, const pt_camera* camera,
                                          const pt_rig* rig, const pt_calibrate_reflectance_options* options,
                                          const char* report_path, pt_progress_fn progress, void* progress_user,
                                          pt_rig* rig_out, pt_calibrate_reflectance_result* result_out);

/* ---- live probe: the probe on a worker thread, for embedding apps */

/* A pt_probe run on a worker thread the plugin owns, on frames of a source it opens (as
 * pt_source_open) or frames the app pushes (pt_live_probe_push: for apps that own the camera).
 * After every processed frame the worker publishes an immutable snapshot (pt_snapshot): the
 * frame's pt_probe_result, a sentence saying why its state is what it is, the world map and
 * its confidence, SH of `sh_order` (radiance, confidence-weighted, layout of pt_sh9_project
 * extended by order: index l*l + l + m), the probe's lighting (SH9, ambient SH9, tracked
 * lights), the share of the map that holds only clipped samples, and what a renderer uploads as
 * it is: the GGX split-sum prefiltered chain (pt_prefilter_chain, one level per roughness) and
 * the irradiance map E(n) of that SH. The derived maps are recomputed only when the map took
 * the frame. Push mode keeps one latest-frame slot: a frame pushed while the previous one is
 * still waiting replaces it and is counted as dropped, so the newest frame is processed and
 * memory stays flat. Threads: pt_live_probe_push, _stats and _wait may be called from any
 * thread at any time (they lock inside); _stop and _destroy from one thread, after the last
 * push has returned. A pt_snapshot is read-only: any thread, until pt_snapshot_release. */
typedef struct pt_live_probe pt_live_probe;
typedef struct pt_snapshot pt_snapshot;

typedef enum pt_push_format {
    PT_PUSH_RGB8 = 0,
    PT_PUSH_RGBA8 = 1,
    PT_PUSH_BGR8 = 2,
    PT_PUSH_BGRA8 = 3,
    PT_PUSH_GRAY8 = 4
} pt_push_format;

#define PT_LIVE_MAX_GGX_LEVELS 16

typedef struct pt_live_options {
    uint32_t struct_size;
    int32_t sh_order;              /* 0..8 (2: SH9) */
    int32_t ggx_count;             /* prefiltered levels, 0..PT_LIVE_MAX_GGX_LEVELS (4); needs a power-of-two env_height */
    double ggx_roughness[PT_LIVE_MAX_GGX_LEVELS]; /* perceptual roughness in (0, 1] (alpha = r^2): 0.25, 0.5, 0.75, 1 */
    int32_t irradiance_height;     /* rows of the SH irradiance map, 0: none (32) */
    int32_t use_source_response;   /* a source declaring its response (frames.json, the studio) sets the probe's,
                                      unless pt_probe_options.response_path is given (1) */
    int64_t max_frames;            /* source: stop after this many frames, 0: its end (0) */
    const char* frames_jsonl_path; /* non-NULL: one line per frame (docs/formats.md#framesjsonl), file truncated at create; copied */
    const char* scene_jsonl_path;  /* two cameras, non-NULL: one line per scene camera frame (docs/formats.md#scenejsonl),
                                      file truncated at create; copied. Refused by a one-camera probe */
} pt_live_options;

PT_API void pt_live_options_defaults(pt_live_options* options);
/* Opens `spec` (as pt_source_open with `source_options`, which may be NULL) and starts the
 * worker on it. `camera` (copied) is the frames' camera; for a studio source it is also the
 * camera filming unless source_options->studio_camera is set. `probe_options` and
 * `live_options` may be NULL (defaults). */
PT_API pt_status pt_live_probe_open(const char* spec, const pt_source_options* source_options, const pt_camera* camera,
                                    const pt_rig* rig, const pt_probe_options* probe_options,
                                    const pt_live_options* live_options, pt_live_probe** out);
/* A live probe that waits for pushed frames. */
PT_API pt_status pt_live_probe_create(const pt_camera* camera, const pt_rig* rig, const pt_probe_options* probe_options,
                                      const pt_live_options* live_options, pt_live_probe** out);
/* Copies one frame (8-bit, `format`, rows `stride_bytes` apart, the camera's size) into the
 * slot and returns at once; the worker converts nothing else. exposure_s 0: unknown; gain 1:
 * unity. An error for a probe that opened a source, or whose worker stopped or failed. */
PT_API pt_status pt_live_probe_push(pt_live_probe* probe, const void* pixels, int32_t width, int32_t height,
                                    size_t stride_bytes, pt_push_format format, double exposure_s, double gain,
                                    double timestamp_s);

typedef enum pt_live_state {
    PT_LIVE_RUNNING = 0,
    PT_LIVE_FINISHED = 1, /* the source ended (or max_frames); bracket frames kept for a tracked member were merged first, as pt_probe_flush does */
    PT_LIVE_FAULTED = 2,  /* the worker failed: pt_live_stats.error says why */
    PT_LIVE_STOPPED = 3
} pt_live_state;

#define PT_LIVE_ERROR_CAPACITY 512

typedef struct pt_live_stats {
    uint32_t struct_size;
    pt_live_state state;
    int64_t received;   /* frames read from the source or pushed */
    int64_t processed;  /* frames the probe ran on (= snapshots published) */
    int64_t dropped;    /* pushed frames replaced unprocessed, plus the threaded source's drops */
    char error[PT_LIVE_ERROR_CAPACITY]; /* PT_LIVE_FAULTED: the failure, NUL-terminated; else "" */
} pt_live_stats;

PT_API pt_status pt_live_probe_stats(const pt_live_probe* probe, pt_live_stats* out);
/* Waits up to timeout_s for a snapshot newer than `after_sequence` (or for the worker to end),
 * then gives the newest one (a new reference the caller releases), or *out = NULL if none was
 * published yet. */
PT_API pt_status pt_live_probe_wait(const pt_live_probe* probe, int64_t after_sequence, double timeout_s,
                                    pt_snapshot** out);
/* Stops the worker and joins it (a blocked source read ends first); snapshots stay valid. */
PT_API void pt_live_probe_stop(pt_live_probe* probe);
PT_API void pt_live_probe_destroy(pt_live_probe* probe);

typedef struct pt_snapshot_info {
    uint32_t struct_size;
    int64_t sequence;           /* 1 for the first */
    int64_t frame_index;        /* the source's index of the frame (pushed: the push count) */
    double exposure_s, gain;    /* as the frame came */
    int32_t has_truth;          /* the studio knows the pose */
    pt_pose truth_T_cm;
    char reason[256];           /* why the state is what it is, NUL-terminated */
    int32_t has_map;            /* a frame went into the map; else no maps, SH or levels */
    int32_t env_width, env_height;
    int32_t sh_order;
    int32_t has_lighting;
    int32_t light_count;
    double clipped_fraction;    /* of the seen texels, those with only clipped samples */
    int32_t ggx_count;
    int32_t irradiance_height;  /* 0: none (width 2 x height) */
    double derive_ms;           /* SH, chain and irradiance of this map; 0 when shared with the previous snapshot */
    int64_t map_sequence;       /* the snapshot whose map (and SH, levels, irradiance) this one shares; itself when new */
    int64_t received, processed, dropped; /* the live probe's counters when it was published */
    /* Last, so that fields appended to pt_probe_result do not move the ones above. */
    pt_probe_result result;     /* the processed frame's (result.struct_size: sizeof(pt_probe_result)) */
} pt_snapshot_info;

PT_API pt_status pt_snapshot_info_get(const pt_snapshot* snapshot, pt_snapshot_info* out);
/* The map (env_width x env_height x 3 floats) and its confidence (x 1); either may be NULL. */
PT_API pt_status pt_snapshot_maps(const pt_snapshot* snapshot, float* rgb, size_t rgb_capacity, float* confidence,
                                  size_t confidence_capacity);
/* (sh_order + 1)^2 RGB triples of radiance; `sh9` and `ambient_sh9` (the probe's lighting,
 * may be NULL) as pt_probe_lighting. */
PT_API pt_status pt_snapshot_sh(const pt_snapshot* snapshot, double* coeffs, size_t capacity, double sh9_out[27],
                                double ambient_sh9_out[27]);
/* The tracked lights, brightest first (capacity >= light_count). */
PT_API pt_status pt_snapshot_lights(const pt_snapshot* snapshot, pt_light* lights_out, size_t capacity, size_t* count_out);
/* The irradiance map: 2 h x h x 3 floats, h = irradiance_height. */
PT_API pt_status pt_snapshot_irradiance(const pt_snapshot* snapshot, float* rgb, size_t capacity);
/* Level `level` of the GGX chain: its roughness, its rows (width 2 x rows) and, if rgb is not
 * NULL, its 2 rows x rows x 3 floats. */
PT_API pt_status pt_snapshot_ggx_level(const pt_snapshot* snapshot, size_t level, double* roughness_out,
                                       int32_t* height_out, float* rgb, size_t capacity);
/* The snapshot's lighting as lighting.json (docs/formats.md#lightingjson), as
 * pt_probe_write_lighting_json. PT_ERROR_NOT_FOUND before the first frame into the map. */
PT_API pt_status pt_snapshot_write_lighting_json(const pt_snapshot* snapshot, const char* path);
PT_API void pt_snapshot_release(pt_snapshot* snapshot);

/* ---- two spheres: the live probe (the second ball: pt_second_sphere; the evidence: pt_light_near_field) */
/* As pt_live_probe_open and pt_live_probe_create, with the rig's second ball (`second` may be
 * NULL or present = 0: one ball). The worker keeps a map of each ball from the same frames and
 * poses, and its snapshots' lights carry their near-field evidence. A studio: source films
 * both balls when source_options->studio_second_sphere is present (its lamps: the spec's
 * point-light options). */
PT_API pt_status pt_live_probe_open_two_spheres(const char* spec, const pt_source_options* source_options,
                                                const pt_camera* camera, const pt_rig* rig,
                                                const pt_second_sphere* second, const pt_probe_options* probe_options,
                                                const pt_live_options* live_options, pt_live_probe** out);
PT_API pt_status pt_live_probe_create_two_spheres(const pt_camera* camera, const pt_rig* rig,
                                                  const pt_second_sphere* second, const pt_probe_options* probe_options,
                                                  const pt_live_options* live_options, pt_live_probe** out);
/* The near-field evidence of the snapshot's lights, in pt_snapshot_lights' order (capacity and
 * errors as there; PT_LIGHT_UNPAIRED for every light of a one-ball rig). */
PT_API pt_status pt_snapshot_lights_near_field(const pt_snapshot* snapshot, pt_light_near_field* out, size_t capacity,
                                               size_t* count_out);

/* ---- host helpers: what a .NET host would otherwise compute itself (one owner per computation) */

/* The brightest compact light of an equirect map: the texels within cone_deg of its brightest
 * texel that are brighter than `threshold` x its luminance. Unit direction toward it (M), the
 * irradiance it gives a surface facing it, its solid angle. Any output may be NULL. */
PT_API pt_status pt_dominant_light(const pt_image* env, double cone_deg, double threshold, double direction_out[3],
                                   double irradiance_out[3], double* solid_angle_sr_out);
/* The same on a measured map and its confidence (float, one channel, the map's size): texels
 * below min_confidence in [0, 1] take no part (a rim texel one short exposure saw grazing can
 * read a near-black code brighter than a smeared sun). No texel sure enough: direction (0,0,0). */
PT_API pt_status pt_dominant_light_confident(const pt_image* env, const pt_image* confidence, double min_confidence, double cone_deg,
                                             double threshold, double direction_out[3], double irradiance_out[3],
                                             double* solid_angle_sr_out);
typedef enum pt_sh_quantity {
    PT_SH_RADIANCE = 0,  /* sum L_lm Y_lm(d) */
    PT_SH_IRRADIANCE = 1 /* E(d) = sum A_l L_lm Y_lm(d), clamped at 0 */
} pt_sh_quantity;
/* Evaluates radiance SH of `order` ((order + 1)^2 RGB triples, layout of pt_sh9_project) at n
 * unit directions (n x 3) into rgb_out (n x 3). */
PT_API pt_status pt_sh_evaluate(const double* coeffs, int32_t order, pt_sh_quantity quantity, const double* directions,
                                size_t n, double* rgb_out, size_t capacity);
/* Rec. 709 luminance of n RGB triples. */
PT_API pt_status pt_luminance(const double* rgb, size_t n, double* out, size_t capacity);
/* Unit directions (M) of the centres of every texel of a width x height equirect map, row-major
 * (width x height x 3 doubles). */
PT_API pt_status pt_envmap_directions(int32_t width, int32_t height, double* directions_out, size_t capacity);
/* Continuous texel coordinates (u, v) of n directions in a width x height map (texel centres at
 * integer + 0.5): the inverse of pt_envmap_directions. */
PT_API pt_status pt_envmap_texels(int32_t width, int32_t height, const double* directions, size_t n, double* uv_out,
                                  size_t capacity);
/* The paper's sphere maps as a renderer looks them up, for the camera rotation of T_cm
 * (orthographic along its +z, OpenCV axes, row 0 the top; texel (col, row) holds the ball's normal
 * m = (x, y, -sqrt(1 - x^2 - y^2)), x = 2 (col + 0.5) / size - 1): `mirror_out` the radiance of
 * `env` toward the reflection of (0, 0, -1), `diffuse_out` the irradiance map `irradiance`
 * (pt_irradiance_map, pt_snapshot_irradiance) at m, divided by pi. Either output may be NULL (its
 * input then too). Float RGB, size x size; the caller destroys them. */
PT_API pt_status pt_camera_sphere_maps(const pt_image* env, const pt_image* irradiance, const pt_pose* T_cm, int32_t size,
                                       pt_image** mirror_out, pt_image** diffuse_out);

#define PT_POSE_FILE_CAPACITY 256
typedef struct pt_pose_entry {
    pt_pose T_cm;
    char file[PT_POSE_FILE_CAPACITY]; /* "" when the entry names none; NUL-terminated */
} pt_pose_entry;
/* Reads a poses.json (docs/formats.md#truth). Writes up to `capacity` entries and their number to
 * *count_out (more than capacity: PT_ERROR_BUFFER_TOO_SMALL with the number in *count_out). */
PT_API pt_status pt_poses_load(const char* path, pt_pose_entry* entries_out, size_t capacity, size_t* count_out);
/* Frames a source holds (a folder's frames.json), -1 when it cannot tell (video, camera, studio loop). */
PT_API pt_status pt_source_frame_count(const pt_source* source, int64_t* count_out);
/* Appends one line for the probe's last processed frame to DIR/frames.jsonl
 * (docs/formats.md#framesjsonl), `frame_index` being the source's index of that frame.
 * PT_ERROR_NOT_FOUND before the first pt_probe_process. */
PT_API pt_status pt_probe_append_frame_jsonl(const pt_probe* probe, int64_t frame_index, const char* path);

/* ---------------------------------------------------------------- two cameras
 * An environment camera fixed near the ball feeds the map (rig.json "environment_camera",
 * docs/formats.md#rigjson); the scene camera moves freely and only its pose is tracked
 * (pt_marker_tracker_*), for rendering. Kept out of pt_rig, which pt_studio_options embeds. */
#define PT_CAMERA_MODEL_PATH_CAPACITY 256
typedef struct pt_environment_camera {
    uint32_t struct_size;
    int32_t present;              /* nonzero: the rig has an environment camera (the fields below hold) */
    pt_pose T_cm;                 /* marker -> environment camera */
    double covariance[36];        /* of (w, t_cm), row-major 6x6: w the rotation in the camera's
                                     frame (R = exp([w]x) R_cm, rad), t_cm in m; from the solve */
    double rotation_sigma_deg[3]; /* 1-sigma about the camera's x, y, z */
    double position_sigma_mm[3];  /* 1-sigma of the camera's centre along M's x, y, z */
    char camera_model[PT_CAMERA_MODEL_PATH_CAPACITY]; /* its .cameramodel relative to rig.json's
                                     folder; "" when not named; NUL-terminated */
} pt_environment_camera;
/* Reads rig.json's environment_camera (present = 0 when it has none). Errors name the file and field. */
PT_API pt_status pt_rig_load_environment_camera(const char* path, pt_environment_camera* out);
/* Sets (present = 0: removes) the environment_camera of the rig.json at `path`, keeping its other fields. */
PT_API pt_status pt_rig_save_environment_camera(const char* path, const pt_environment_camera* camera);

/* A probe for a camera that does not move: every frame is unwrapped at `T_cm` (the tag is not
 * searched, the blur check is off); the pt_probe_* functions work on it as on any probe. The
 * tag's place must be inside the camera's image (PT_ERROR_INVALID_ARGUMENT otherwise). */
PT_API pt_status pt_probe_create_fixed_camera(const pt_camera* camera, const pt_rig* rig, const pt_pose* T_cm,
                                              const pt_probe_options* options, pt_probe** out);

/* Which environment frame a scene frame renders with. Rule (latest): feed frames in time order,
 * an environment frame before a scene frame of the same time; a scene frame at t uses the map
 * as it is after every environment frame at or before t. */
typedef struct pt_scene_match {
    uint32_t struct_size;
    int32_t has_map;               /* an environment frame went into the map */
    int64_t environment_index;     /* the newest such frame (its pt_probe_result.index); -1 */
    double environment_timestamp_s;
    double age_s;                  /* scene_timestamp_s - its timestamp */
    int32_t stale;                 /* age_s > max_age_s, or no map yet */
} pt_scene_match;
PT_API pt_status pt_probe_match_scene_frame(const pt_probe* environment_probe, double scene_timestamp_s, double max_age_s,
                                            pt_scene_match* out);

/* The scene camera: tracks the rig's tag (smoothed pose for rendering) and matches each frame
 * to the environment probe (pt_probe_match_scene_frame's rule). It never unwraps. */
typedef struct pt_scene_camera pt_scene_camera;
typedef struct pt_scene_frame {
    uint32_t struct_size;
    int32_t pose_valid;            /* the tag was found */
    int32_t hamming;               /* bits corrected (> 0: partly hidden) */
    pt_pose pose;                  /* smoothed T_cm, for rendering */
    pt_pose pose_raw;              /* unsmoothed, for measuring */
    double track_ms;
    pt_scene_match match;
} pt_scene_frame;
/* `camera` and `rig` are copied; `options` may be NULL (its response is the frames'). */
PT_API pt_status pt_scene_camera_create(const pt_camera* camera, const pt_rig* rig, const pt_probe_options* options,
                                        pt_scene_camera** out);
PT_API void pt_scene_camera_destroy(pt_scene_camera* scene);
/* One scene frame (8-bit RGB of the camera's size) at `timestamp_s`, matched to `environment_probe`. */
PT_API pt_status pt_scene_camera_process(pt_scene_camera* scene, const pt_image* frame, double timestamp_s,
                                         const pt_probe* environment_probe, double max_age_s, pt_scene_frame* out);

/* The scene frame matched to a live probe of the environment camera (pt_live_probe_open_fixed_camera):
 * its newest snapshot's map (the latest rule; age_s < 0 when that frame is newer than the scene frame). */
PT_API pt_status pt_scene_camera_process_live(pt_scene_camera* scene, const pt_image* frame, double timestamp_s,
                                              const pt_live_probe* environment_probe, double max_age_s, pt_scene_frame* out);
/* As pt_live_probe_open, for a fixed camera at `T_cm` (the environment camera): the worker reads
 * `spec` and unwraps every frame at that pose (pt_probe_create_fixed_camera). */
PT_API pt_status pt_live_probe_open_fixed_camera(const char* spec, const pt_source_options* source_options, const pt_camera* camera,
                                                 const pt_rig* rig, const pt_pose* T_cm, const pt_probe_options* probe_options,
                                                 const pt_live_options* live_options, pt_live_probe** out);

/* Both cameras as two sources of one live probe: the worker takes the environment camera's
 * frames (`environment_spec`, unwrapped at `environment_T_cm`) and the scene camera's
 * (`scene_spec`, tracked) in time order, an environment frame first on a tie, and publishes a
 * snapshot after each: its map, lights and result the environment camera's, its scene frame
 * (pt_snapshot_scene) the newest scene frame matched to the map after every environment frame at
 * or before it (stale beyond max_age_s). `source_options` open both sources; live max_frames
 * counts both cameras' frames, frames.jsonl gets the environment camera's. Either source may
 * declare the response (use_source_response): the environment's sets the probe's, the scene's
 * the tracker's. The pt_live_probe_* functions work on it (pt_live_probe_push feeds the
 * environment camera in push mode). */
PT_API pt_status pt_live_probe_open_two_cameras(const char* scene_spec, const char* environment_spec,
                                                const pt_source_options* source_options, const pt_camera* scene_camera,
                                                const pt_camera* environment_camera, const pt_rig* rig,
                                                const pt_pose* environment_T_cm, double max_age_s,
                                                const pt_probe_options* probe_options, const pt_live_options* live_options,
                                                pt_live_probe** out);
/* As above in push mode: pt_live_probe_push gives environment camera frames,
 * pt_live_probe_push_scene scene camera frames; with both slots full the older goes first. */
PT_API pt_status pt_live_probe_create_two_cameras(const pt_camera* scene_camera, const pt_camera* environment_camera,
                                                  const pt_rig* rig, const pt_pose* environment_T_cm, double max_age_s,
                                                  const pt_probe_options* probe_options, const pt_live_options* live_options,
                                                  pt_live_probe** out);
/* A scene camera frame (its camera's size), as pt_live_probe_push. PT_ERROR_INVALID_ARGUMENT on
 * a probe without a scene camera or one that reads its own sources. */
PT_API pt_status pt_live_probe_push_scene(pt_live_probe* probe, const void* pixels, int32_t width, int32_t height,
                                          size_t stride_bytes, pt_push_format format, double exposure_s, double gain,
                                          double timestamp_s);
typedef struct pt_snapshot_scene {
    uint32_t struct_size;
    int32_t has_scene;             /* a scene frame was processed (else the fields below are zero) */
    int32_t newest_is_scene;       /* the snapshot was published for this scene frame (0: for an
                                      environment frame after it; the match is then the older one) */
    int64_t scene_index;           /* the scene source's index of the frame (pushed: the scene push count) */
    double scene_timestamp_s;
    int32_t has_truth;             /* the studio's true pose of the scene frame is known */
    pt_pose truth_T_cm;
    pt_scene_frame frame;          /* its pose for rendering and the environment frame it renders with */
} pt_snapshot_scene;
/* The snapshot's newest scene frame (has_scene = 0 for a one-camera probe or before the first). */
PT_API pt_status pt_snapshot_scene_get(const pt_snapshot* snapshot, pt_snapshot_scene* out);

/* `calibrate rig-camera`: the environment camera's pose in M from its own frames of the tag
 * (one Ceres problem over the one pose, every frame's corners; frames that disagree are refused). */
typedef struct pt_calibrate_rig_camera_options {
    uint32_t struct_size;
    double loss_px;                /* Huber scale, pixels (default 1) */
    int32_t min_frames;            /* refuse fewer frames that see the tag (default 1) */
    double corner_bias_px;         /* a corner error shared by every frame, in the sigmas (default 0.15) */
    double max_frame_rms_px;       /* refuse a frame above max(this, 4 x the median frame's) corner RMS (default 1) */
} pt_calibrate_rig_camera_options;
typedef struct pt_calibrate_rig_camera_result {
    uint32_t struct_size;
    pt_environment_camera camera;  /* present = 1; camera_model "" */
    double corner_rms_px, noise_sigma_px, time_s;
    int32_t frames_used, frames_rejected;
    char rejected[PT_SPHERE_REJECTED_CAPACITY]; /* "file: why" lines joined by '\n', truncated; NUL-terminated */
} pt_calibrate_rig_camera_result;
PT_API void pt_calibrate_rig_camera_options_defaults(pt_calibrate_rig_camera_options* options);
/* From `image_count` 8-bit frames (paths) of the fixed camera `camera` seeing the rig's tag.
 * No frame with the tag: PT_ERROR_NOT_FOUND saying why per file. `report_path` (may be NULL)
 * receives report.json (docs/formats.md); `result_out` must be given. */
PT_API pt_status pt_calibrate_rig_camera(const char* const* image_paths, size_t image_count, const pt_camera* camera,
                                         const pt_rig* rig, const pt_calibrate_rig_camera_options* options,
                                         const char* report_path, pt_progress_fn progress, void* progress_user,
                                         pt_calibrate_rig_camera_result* result_out);

/* The studio's environment camera beside a sequence: `studio` is created with that camera's
 * model (pt_studio_environment_camera_defaults gives the default webcam and pose); writes
 * out_dir/env/ (frames, frames.json, camera.cameramodel) and out_dir/truth/env_camera.json.
 * `scene` gives the exposures, seed, JPEG quality and the duration; frames at fps from
 * time_offset_s (frame_count 0: as many as cover the scene's duration). */
typedef struct pt_environment_camera_options {
    uint32_t struct_size;
    pt_pose T_cm;
    double fps;                    /* 15 */
    double time_offset_s;          /* 0.013 */
    int32_t frame_count;           /* 0 */
} pt_environment_camera_options;
/* The default: a 640x480 pinhole webcam (60 deg), 0.30 m from the rig's ball, seeing ball and tag. */
PT_API pt_status pt_studio_environment_camera_defaults(const pt_rig* rig, pt_environment_camera_options* options,
                                                       pt_camera** camera_out);
/* The fisheye environment camera: a 1280x960 stereographic lens (170 deg), 0.16 m from the
 * rig's ball and 8 cm above the table, looking at the ball (the tag ~40 deg off its axis). */
PT_API pt_status pt_studio_fisheye_environment_camera_defaults(const pt_rig* rig, pt_environment_camera_options* options,
                                                               pt_camera** camera_out);
PT_API pt_status pt_studio_write_environment_camera(const pt_studio* studio, const pt_environment_camera_options* options,
                                                    const pt_sequence_options* scene, const char* out_dir,
                                                    pt_progress_fn progress, void* progress_user);

#ifdef __cplusplus
}
#endif

#endif /* PROBETOOL_H */
