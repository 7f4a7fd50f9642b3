// The dataset stream reader: EuRoC-style headers with units, comments, CRLF, extra columns, and
// one clear error (file:line) for every kind of broken stream.
#include <gtest/gtest.h>

#include <string>

#include "app/io/dataset_reader.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

const std::vector<ColumnSpec> kCols{{"x", "mm"}, {"y", "mm"}, {"nx", ""}, {"ny", ""}};

// The InputError message of parsing `text`, or "" when it parses.
std::string error_of(const std::string& text, const std::vector<ColumnSpec>& cols = kCols) {
  try {
    parse_stream_csv(text, "path/data.csv", cols);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(StreamCsv, ReadsCommentsCrlfAndExtraColumns) {
  const std::string text =
      "# written by another tool\r\n"
      "# rate: 1 kHz\r\n"
      "#timestamp [ns], x [mm] ,y [mm],nx [1],ny [-],temperature [degC]\r\n"
      "1000,1.5,-2.25,0.6,0.8,21.0\r\n"
      "# a comment between rows\r\n"
      "\r\n"
      "2000, 3e-1 ,4,1,0,22,extra,fields\r\n";
  const StreamTable t = parse_stream_csv(text, "path/data.csv", kCols);
  ASSERT_EQ(t.t_ns.size(), 2u);
  EXPECT_EQ(t.t_ns[0], 1000);
  EXPECT_EQ(t.t_ns[1], 2000);
  EXPECT_EQ(t.line[0], 4);
  EXPECT_EQ(t.line[1], 7);
  ASSERT_EQ(t.values.size(), 4u);
  EXPECT_DOUBLE_EQ(t.values[0][0], 1.5);
  EXPECT_DOUBLE_EQ(t.values[1][0], -2.25);
  EXPECT_DOUBLE_EQ(t.values[3][0], 0.8);
  EXPECT_DOUBLE_EQ(t.values[0][1], 0.3);
  EXPECT_DOUBLE_EQ(t.values[1][1], 4.0);
}

TEST(StreamCsv, AcceptsUnitSpellingsOfTorque) {
  const std::vector<ColumnSpec> cols{{"fx", "N"}, {"tx", "N m"}};
  EXPECT_EQ(error_of("#timestamp [ns],fx [N],tx [Nm]\n1,2,3\n", cols), "");
  EXPECT_EQ(error_of("#timestamp [ns],FX [N],tx [N*m]\n1,2,3\n", cols), "");
  EXPECT_NE(error_of("#timestamp [ns],fx [N],tx [N mm]\n1,2,3\n", cols), "");
}

TEST(StreamCsv, TextColumnForFilenames) {
  const StreamTable t = parse_stream_csv("#timestamp [ns],filename\n5,5.png\n9,9.png\n", "cam0/data.csv",
                                         {{"filename", ""}}, true);
  ASSERT_EQ(t.text.size(), 2u);
  EXPECT_EQ(t.text[1], "9.png");
  EXPECT_TRUE(t.values.empty());
}

TEST(StreamCsv, WrongUnitNamesFileLineAndColumn) {
  const std::string e = error_of("# comment\n#timestamp [ns],x [m],y [mm],nx,ny\n1,2,3,1,0\n");
  EXPECT_NE(e.find("path/data.csv:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("x [m]"), std::string::npos) << e;
  EXPECT_NE(e.find("wrong unit"), std::string::npos) << e;
  EXPECT_NE(error_of("#timestamp [ns],x,y [mm],nx,ny\n1,2,3,1,0\n"), "");            // unit missing
  EXPECT_NE(error_of("#timestamp [s],x [mm],y [mm],nx,ny\n1,2,3,1,0\n"), "");        // time not in ns
  EXPECT_NE(error_of("#timestamp [ns],x [mm],y [mm],nx [mm],ny\n1,2,3,1,0\n"), "");  // unit on a ratio
}

TEST(StreamCsv, WrongOrMissingColumns) {
  EXPECT_NE(error_of("#timestamp [ns],y [mm],x [mm],nx,ny\n1,2,3,1,0\n").find(":1: column 2 'y [mm]'"),
            std::string::npos);
  EXPECT_NE(error_of("#timestamp [ns],x [mm],y [mm],nx\n1,2,3,1,0\n").find(":1: header has 4 columns"),
            std::string::npos);
}

TEST(StreamCsv, NanAndInfAreRejectedWithLine) {
  const std::string head = "#timestamp [ns],x [mm],y [mm],nx,ny\n1,2,3,1,0\n";
  std::string e = error_of(head + "2,nan,3,1,0\n");
  EXPECT_NE(e.find("path/data.csv:3: column 2 (x) is nan, not a finite number"), std::string::npos) << e;
  e = error_of(head + "2,1,-inf,1,0\n");
  EXPECT_NE(e.find("path/data.csv:3: column 3 (y)"), std::string::npos) << e;
}

TEST(StreamCsv, NonNumericAndEmptyFields) {
  const std::string head = "#timestamp [ns],x [mm],y [mm],nx,ny\n";
  EXPECT_NE(error_of(head + "1,2,abc,1,0\n").find(":2: column 3 (y) 'abc' is not a number"), std::string::npos);
  EXPECT_NE(error_of(head + "1,2,,1,0\n").find(":2: column 3 (y) '' is not a number"), std::string::npos);
  EXPECT_NE(error_of(head + "1,2,3 4,1,0\n").find(":2:"), std::string::npos);
  EXPECT_NE(error_of(head + "1.5,2,3,1,0\n").find(":2: time stamp '1.5' is not an integer"), std::string::npos);
}

TEST(StreamCsv, UnsortedAndDuplicateStamps) {
  const std::string head = "#timestamp [ns],x [mm],y [mm],nx,ny\n";
  std::string e = error_of(head + "10,0,0,1,0\n20,0,0,1,0\n15,0,0,1,0\n");
  EXPECT_NE(e.find(":4: time stamp 15 is not after the previous one (20 on line 3)"), std::string::npos) << e;
  e = error_of(head + "10,0,0,1,0\n10,0,0,1,0\n");
  EXPECT_NE(e.find(":3: duplicate time stamp 10"), std::string::npos) << e;
}

TEST(StreamCsv, TruncatedFile) {
  const std::string e = error_of("#timestamp [ns],x [mm],y [mm],nx,ny\n1,2,3,1,0\n2,2,3");
  EXPECT_NE(e.find("path/data.csv:3: too few columns: 3, expected 5 (file truncated?)"), std::string::npos) << e;
}

TEST(StreamCsv, EmptyStreamAndMissingHeader) {
  EXPECT_NE(error_of("#timestamp [ns],x [mm],y [mm],nx,ny\n# nothing\n").find(":1: empty stream"), std::string::npos);
  EXPECT_NE(error_of("").find("no header line"), std::string::npos);
  EXPECT_NE(error_of("1,2,3,1,0\n").find(":1: data before the header line"), std::string::npos);
  // A header without '#' (pandas, MATLAB) is accepted.
  EXPECT_EQ(error_of("timestamp [ns],x [mm],y [mm],nx,ny\n1,2,3,1,0\n"), "");
}

}  // namespace
}  // namespace sram::app
