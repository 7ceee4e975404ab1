// The C ABI: version and errors, images, photographs (probetool.h's section of that name). It only translates:
// argument checks, struct copy-in/out, exceptions to status (abi_internal.hpp).
#include "abi_internal.hpp"

extern "C" {

PT_API void pt_version(int* major, int* minor, int* patch) {
    if (major) *major = PT_VERSION_MAJOR;
    if (minor) *minor = PT_VERSION_MINOR;
    if (patch) *patch = PT_VERSION_PATCH;
}

PT_API const char* pt_last_error(void) { return pt_abi::g_last_error.c_str(); }

PT_API const char* pt_status_name(pt_status s) {
    switch (enum_value(s)) {
    case PT_OK: return "PT_OK";
    case PT_ERROR_INVALID_ARGUMENT: return "PT_ERROR_INVALID_ARGUMENT";
    case PT_ERROR_IO: return "PT_ERROR_IO";
    case PT_ERROR_FORMAT: return "PT_ERROR_FORMAT";
    case PT_ERROR_BUFFER_TOO_SMALL: return "PT_ERROR_BUFFER_TOO_SMALL";
    case PT_ERROR_NOT_FOUND: return "PT_ERROR_NOT_FOUND";
    case PT_ERROR_CANCELLED: return "PT_ERROR_CANCELLED";
    case PT_ERROR_INTERNAL: return "PT_ERROR_INTERNAL";
    }
    return "PT_ERROR_UNKNOWN";
}

/* ---------------------------------------------------------------- images */

PT_API pt_status pt_image_create(int32_t width, int32_t height, int32_t channels, pt_pixel_type type, pt_image** out) {
    return guarded([&] {
        need(out, "out");
        pt::require(width > 0 && height > 0 && width <= 65536 && height <= 65536, "width, height: must be 1..65536");
        pt::require(channels == 1 || channels == 3 || channels == 4, "channels: must be 1, 3 or 4");
        pt::require(enum_value(type) == PT_PIXEL_U8 || enum_value(type) == PT_PIXEL_F32, "type: must be PT_PIXEL_U8 or PT_PIXEL_F32");
        *out = new pt_image{cv::Mat(height, width, channels_to_cv(channels, type), cv::Scalar::all(0))};
    });
}

PT_API pt_status pt_image_load(const char* path, pt_load_report* report, pt_image** out) {
    return guarded([&] {
        need(path, "path");
        need(out, "out");
        if (report) need_struct(report, "report");
        pt::LoadReport r;
        cv::Mat m = pt::load_image(path, &r);
        auto image = std::make_unique<pt_image>(pt_image{std::move(m)});
        if (report) copy_out(pt_load_report{sizeof(pt_load_report), r.negative_count, r.nan_count, r.inf_count, r.most_negative}, report, "report");
        *out = image.release();
    });
}

PT_API pt_status pt_image_save(const pt_image* image, const char* path, int exr_float32) {
    return guarded([&] {
        need(image, "image");
        need(path, "path");
        pt::save_image(image->mat, path, exr_float32 != 0);
    });
}

PT_API void pt_image_destroy(pt_image* image) { delete image; }

PT_API pt_status pt_image_get_info(const pt_image* image, pt_image_info* out) {
    return guarded([&] {
        need(image, "image");
        const pt_image_info info{image->mat.cols, image->mat.rows, image->mat.channels(),
                                 image->mat.depth() == CV_8U ? PT_PIXEL_U8 : PT_PIXEL_F32};
        copy_out(info, out, "out");
    });
}

PT_API pt_status pt_image_read_pixels(const pt_image* image, void* buffer, size_t capacity) {
    return guarded([&] {
        need(image, "image");
        need(buffer, "buffer");
        const size_t n = byte_size(image->mat);
        need_capacity(n, capacity, "buffer", "bytes");
        const cv::Mat m = image->mat.isContinuous() ? image->mat : image->mat.clone();
        std::memcpy(buffer, m.data, n);
    });
}

PT_API pt_status pt_image_write_pixels(pt_image* image, const void* buffer, size_t size) {
    return guarded([&] {
        need(image, "image");
        need(buffer, "buffer");
        const size_t n = byte_size(image->mat);
        if (size != n) pt::fail(pt::Status::InvalidArgument, "size_bytes: the image holds " + std::to_string(n) + " bytes, got " + std::to_string(size));
        std::memcpy(image->mat.data, buffer, n);
    });
}

/* ---------------------------------------------------------------- photographs */

// C++ helpers of this block (templates cannot have C linkage).
extern "C++" {
}  // extern "C++"

PT_API void pt_photo_options_defaults(pt_photo_options* options) {
    if (!options) return;
    const pt::PhotoReadOptions d;
    options->struct_size = sizeof *options;
    options->max_pixels = d.max_pixels;
    options->apply_orientation = d.apply_orientation ? 1 : 0;
    options->raw_half_size = d.raw_half_size ? 1 : 0;
}

PT_API pt_status pt_photo_info_read(const char* path, const pt_photo_options* options, pt_photo_info* out) {
    return guarded([&] {
        need(path, "path");
        need_struct(out, "out");
        copy_out(photo_info_of(pt::read_photo_info(path, photo_options(options))), out, "out");
    });
}

PT_API pt_status pt_photo_load(const char* path, const pt_photo_options* options, pt_image** image_out, pt_photo_info* info_out) {
    return guarded([&] {
        need(path, "path");
        need(image_out, "image_out");
        if (info_out) need_struct(info_out, "info_out");
        pt::Photo photo = pt::read_photo(path, photo_options(options));
        cv::Mat m = std::move(photo.image);
        if (m.depth() == CV_16U) m.convertTo(m, CV_MAKETYPE(CV_32F, m.channels()), 1.0 / 65535.0);
        auto image = std::make_unique<pt_image>(pt_image{std::move(m)});
        if (info_out) copy_out(photo_info_of(photo.info), info_out, "info_out");
        *image_out = image.release();
    });
}

PT_API pt_status pt_photo_write_jpeg(const pt_image* rgb8, const char* path, int32_t quality, const pt_photo_metadata* metadata) {
    return guarded([&] {
        need(rgb8, "rgb8");
        need(path, "path");
        if (metadata) need_struct(metadata, "metadata");
        pt::write_jpeg(path, rgb8->mat, quality, metadata ? photo_metadata_from(*metadata) : pt::PhotoMetadata{});
    });
}

PT_API pt_status pt_photo_write_dng(const pt_image* linear_rgb, const char* path, const pt_photo_metadata* metadata) {
    return guarded([&] {
        need(linear_rgb, "linear_rgb");
        need(path, "path");
        if (metadata) need_struct(metadata, "metadata");
        const cv::Mat& m = linear_rgb->mat;
        pt::require(m.type() == CV_32FC3, std::string(path) + ": pt_photo_write_dng needs a PT_PIXEL_F32 RGB image");
        double lo, hi;
        cv::minMaxLoc(m.reshape(1), &lo, &hi);
        pt::require(lo >= 0 && hi <= 1 && std::isfinite(hi), std::string(path) + ": DNG values must be in [0,1] (1 = white level), they span " +
                                                                 std::to_string(lo) + ".." + std::to_string(hi));
        cv::Mat u16;
        m.convertTo(u16, CV_16UC3, 65535.0);
        pt::write_dng(path, u16, metadata ? photo_metadata_from(*metadata) : pt::PhotoMetadata{});
    });
}

/* ---------------------------------------------------------------- cameras */

}  // extern "C"
