// merge_statistics: what pt_hdr_merge reports, computed by the stage (not the ABI).
#include "core/error.hpp"
#include "hdr/hdr.hpp"

#include <gtest/gtest.h>

using namespace pt;

TEST(HdrMergeStatistics, CountsClippedAndUnmeasuredPixelsAndTheExposureRange) {
    std::vector<Exposure> bracket(3);
    bracket[0].exposure_s = 0.01;
    bracket[1].exposure_s = 0.0025;
    bracket[2].exposure_s = 0.04;
    MergeResult m;
    m.radiance = cv::Mat(2, 3, CV_32FC3, cv::Scalar(0.5, 0.25, 0.125));
    m.radiance.at<cv::Vec3f>(1, 2) = cv::Vec3f(0.1f, 7.5f, 0.2f);
    m.clipped = cv::Mat::zeros(2, 3, CV_8UC1);
    m.clipped.at<uint8_t>(0, 1) = 4;  // blue clipped at every exposure
    m.weight = cv::Mat(2, 3, CV_32FC3, cv::Scalar(1, 1, 1));
    m.weight.at<cv::Vec3f>(1, 0) = cv::Vec3f(1, 0, 1);  // green never measured: unmeasured
    m.weight.at<cv::Vec3f>(0, 1) = cv::Vec3f(0, 0, 0);  // clipped, so not counted as unmeasured
    const MergeStatistics s = merge_statistics(bracket, m);
    EXPECT_EQ(s.frame_count, 3);
    EXPECT_DOUBLE_EQ(s.min_exposure_s, 0.0025);
    EXPECT_DOUBLE_EQ(s.max_exposure_s, 0.04);
    EXPECT_EQ(s.clipped_pixels, 1);
    EXPECT_EQ(s.unmeasured_pixels, 1);
    EXPECT_FLOAT_EQ(static_cast<float>(s.max_radiance), 7.5f);
    EXPECT_THROW(merge_statistics({}, m), Error);
}
