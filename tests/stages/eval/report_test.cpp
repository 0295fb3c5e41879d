// The self-contained HTML report.
#include "stages/eval/report.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "tests/test_paths.h"

namespace tistsl::stages {
namespace {

std::vector<unsigned char> base64_decode(const std::string& text) {
  const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<unsigned char> bytes;
  unsigned int buffer = 0;
  int bits = 0;
  for (const char c : text) {
    if (c == '=') break;
    buffer = (buffer << 6) | static_cast<unsigned int>(alphabet.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bytes.push_back(static_cast<unsigned char>((buffer >> bits) & 0xFF));
    }
  }
  return bytes;
}

std::vector<unsigned char> bytes_of(const std::string& text) { return {text.begin(), text.end()}; }

TEST(Base64, MatchesTheRfc4648TestVectors) {
  EXPECT_EQ(base64_encode(bytes_of("")), "");
  EXPECT_EQ(base64_encode(bytes_of("f")), "Zg==");
  EXPECT_EQ(base64_encode(bytes_of("fo")), "Zm8=");
  EXPECT_EQ(base64_encode(bytes_of("foo")), "Zm9v");
  EXPECT_EQ(base64_encode(bytes_of("foob")), "Zm9vYg==");
  EXPECT_EQ(base64_encode(bytes_of("fooba")), "Zm9vYmE=");
  EXPECT_EQ(base64_encode(bytes_of("foobar")), "Zm9vYmFy");
  EXPECT_EQ(base64_encode({0xFF, 0xFE}), "//4=");
}

TEST(PngDataUri, DecodesBackToTheSameImage) {
  cv::Mat image(5, 7, CV_8UC3);
  cv::randu(image, 0, 255);
  const std::string uri = png_data_uri(image);
  const std::string prefix = "data:image/png;base64,";
  ASSERT_EQ(uri.rfind(prefix, 0), 0u);
  const cv::Mat decoded = cv::imdecode(base64_decode(uri.substr(prefix.size())), cv::IMREAD_COLOR);
  ASSERT_EQ(decoded.size(), image.size());
  EXPECT_EQ(cv::norm(decoded, image, cv::NORM_INF), 0.0);
  EXPECT_THROW(png_data_uri(cv::Mat()), std::runtime_error);
}

TEST(ReportHtml, EmbedsTablesAndPictures) {
  SequenceEvaluator evaluator("seq<1>", {});
  evaluator.add(cv::Mat(2, 2, CV_32FC1, cv::Scalar(11)), cv::Mat(2, 2, CV_32FC1, cv::Scalar(10)));
  const EvaluationResult result = summarize({evaluator.result()}, EvalProtocol::kCodd, false);
  ReportPage page;
  page.command = "tistsl eval --pred a & b";
  page.methods = {{"ours", &result}};
  page.sections.push_back({"Sequence seq<1>", "", {{"a picture", cv::Mat(3, 3, CV_8UC3)}}});
  const std::string html = render_report_html(page);
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("tistsl eval --pred a &amp; b"), std::string::npos);
  EXPECT_NE(html.find("seq&lt;1&gt;"), std::string::npos);
  EXPECT_EQ(html.find("seq<1>"), std::string::npos);
  EXPECT_NE(html.find("<td>1.0000</td>"), std::string::npos);  // EPE
  EXPECT_NE(html.find("src=\"data:image/png;base64,"), std::string::npos);
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  const std::string path = tistsl::testing::scratch_dir("report") + "/out/report.html";
  write_report_html(path, page);
  std::ifstream in(path);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), html);
}

}  // namespace
}  // namespace tistsl::stages
