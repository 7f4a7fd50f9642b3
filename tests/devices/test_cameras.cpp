// Cameras: the renderer, a folder of images, a video file through VideoCapture, and Aravis's own
// fake GigE Vision camera bound to 127.0.0.1.
#include <gtest/gtest.h>

#include <arv.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "vision/devices/aravis_camera.hpp"
#include "vision/devices/files_camera.hpp"
#include "vision/devices/opencv_camera.hpp"
#include "vision/devices/sim_camera.hpp"

using namespace sram;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("sram_test_cameras_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

}  // namespace

TEST(SimCamera, RendersAnEmptyTableAtTheCameraSize) {
  CameraModel cam = look_at_camera(320, 240, Eigen::Vector3d(0, 0, 500), Eigen::Vector2d(0, 0), 0.5);
  SimCamera c(cam, {}, {});
  cv::Mat img;
  int64_t t = 0;
  std::string err;
  ASSERT_TRUE(c.grab(img, t, err)) << err;
  EXPECT_EQ(img.cols, 320);
  EXPECT_EQ(img.rows, 240);
  EXPECT_EQ(c.width(), 320);
  EXPECT_GT(t, 0);
  // An empty table: every pixel near the table level (60), none near the part level (190).
  double mn, mx;
  cv::minMaxLoc(img, &mn, &mx);
  EXPECT_LT(mx, 120);
}

TEST(FilesCamera, ReadsTheFolderInNameOrderAndRefusesOtherSizes) {
  fs::path d = temp_dir("files");
  cv::imwrite((d / "b.png").string(), cv::Mat(30, 40, CV_8UC1, cv::Scalar(200)));
  cv::imwrite((d / "a.png").string(), cv::Mat(30, 40, CV_8UC1, cv::Scalar(100)));
  std::string err;
  FilesCamera c(d.string());
  ASSERT_TRUE(c.open(err)) << err;
  EXPECT_EQ(c.count(), 2u);
  cv::Mat img;
  int64_t t;
  ASSERT_TRUE(c.grab(img, t, err)) << err;
  EXPECT_EQ(img.at<uint8_t>(0, 0), 100);   // a.png first
  ASSERT_TRUE(c.grab(img, t, err));
  EXPECT_EQ(img.at<uint8_t>(0, 0), 200);
  cv::imwrite((d / "c.png").string(), cv::Mat(31, 40, CV_8UC1, cv::Scalar(0)));
  FilesCamera c2(d.string());
  ASSERT_TRUE(c2.open(err));
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(c2.grab(img, t, err));
  EXPECT_FALSE(c2.grab(img, t, err));
  EXPECT_NE(err.find("c.png"), std::string::npos) << err;
  FilesCamera none((d / "missing").string());
  EXPECT_FALSE(none.open(err));
  EXPECT_NE(err.find("not a folder"), std::string::npos);
  fs::remove_all(d);
}

TEST(OpenCvCamera, OpensAVideoFile) {
  fs::path d = temp_dir("video");
  std::string file = (d / "clip.avi").string();
  {
    cv::VideoWriter w(file, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cv::Size(64, 48), false);
    if (!w.isOpened()) GTEST_SKIP() << "this OpenCV build cannot write MJPG AVI";
    for (int i = 0; i < 3; ++i) w.write(cv::Mat(48, 64, CV_8UC1, cv::Scalar(50 * i)));
  }
  std::string err;
  OpenCvCamera c(file);
  ASSERT_TRUE(c.open(err)) << err;
  EXPECT_EQ(c.width(), 64);
  EXPECT_EQ(c.height(), 48);
  cv::Mat img;
  int64_t t;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(c.grab(img, t, err)) << i << err;
  EXPECT_FALSE(c.grab(img, t, err));
  EXPECT_NE(err.find("no frame"), std::string::npos);
  OpenCvCamera missing((d / "nothing.avi").string());
  EXPECT_FALSE(missing.open(err));
  fs::remove_all(d);
}

// Aravis's fake GigE camera (the library's ArvGvFakeCamera, what arv-fake-gv-camera-0.8 runs;
// Debian's aravis-tools-cli does not ship that program) serves GVCP on 127.0.0.1:3956 - the port
// GigE Vision fixes - and streams to the port our client asks for.
TEST(AravisCamera, AcquiresFromTheFakeGigECameraOnLoopback) {
  ArvGvFakeCamera* fake = arv_gv_fake_camera_new("127.0.0.1", "SRAM01");
  if (!fake || !arv_gv_fake_camera_is_running(fake)) {
    if (fake) g_object_unref(fake);
    GTEST_SKIP() << "Aravis's fake GigE camera cannot bind 127.0.0.1:3956 (port taken by another test run?)";
  }
  {
    AravisCamera cam("127.0.0.1");
    std::string err;
    ASSERT_TRUE(cam.open(err)) << err;
    EXPECT_GT(cam.width(), 0);
    EXPECT_GT(cam.height(), 0);
    cv::Mat img;
    int64_t t = 0;
    ASSERT_TRUE(cam.grab(img, t, err, 3000)) << err;
    EXPECT_EQ(img.cols, cam.width());
    EXPECT_EQ(img.rows, cam.height());
    EXPECT_EQ(img.type(), CV_8UC1);
    double mn, mx;
    cv::minMaxLoc(img, &mn, &mx);
    EXPECT_LT(mn, mx) << "the fake camera draws a pattern, not a flat frame";
  }
  g_object_unref(fake);
}

TEST(AravisCamera, NoCameraAtTheAddressIsAClearError) {
  // 127.0.0.2 is loopback too (nothing is sent off this machine); no fake camera there.
  AravisCamera cam("127.0.0.2");
  std::string err;
  EXPECT_FALSE(cam.open(err));
  EXPECT_NE(err.find("127.0.0.2"), std::string::npos) << err;
}
