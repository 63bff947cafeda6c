// io::CsvText: every number reads back as exactly the double written (the property the time-series CSVs promise),
// whatever the size hint, and the table's layout (header, commas, rows) is the one a CSV reader expects.
#include "emff/io/csv_text.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator)) parts.push_back(part);
  return parts;
}

TEST(CsvText, EveryDoubleReadsBackBitForBitThroughStrtod) {
  // Random bit patterns cover every exponent (subnormals included); the edge values are listed.
  std::mt19937_64 bits(20261217);
  std::vector<double> values = {0.0,
                                -0.0,
                                1.0,
                                -1.0,
                                0.1,
                                1e-6,
                                36000.0,
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::denorm_min(),
                                std::numeric_limits<double>::max(),
                                -std::numeric_limits<double>::max(),
                                std::nextafter(1.0, 2.0)};
  while (values.size() < 20000) {
    const double v = std::bit_cast<double>(bits());
    if (std::isfinite(v)) values.push_back(v);
  }
  // A hint of one row of one column: the buffer must grow many times and keep what it holds.
  emff::io::CsvText csv("value", 1, 1);
  for (const double v : values) {
    csv.number(v);
    csv.end_row();
  }
  const std::vector<std::string> lines = split(csv.take(), '\n');
  ASSERT_EQ(lines.size(), values.size() + 1);
  EXPECT_EQ(lines[0], "value");
  for (std::size_t k = 0; k < values.size(); ++k) {
    const double read = std::strtod(lines[k + 1].c_str(), nullptr);  // C's reader, not the writer's own
    ASSERT_EQ(std::bit_cast<std::uint64_t>(read), std::bit_cast<std::uint64_t>(values[k])) << lines[k + 1];
  }
}

TEST(CsvText, RowsHaveTheirFieldsInOrderSeparatedByCommas) {
  emff::io::CsvText csv("t,a,b,verdict", 2, 4);
  const std::vector<double> ab = {2.5, -3.0};
  csv.number(0.0);
  csv.numbers(ab);
  csv.field("converged");
  csv.end_row();
  csv.number(20.0);
  csv.numbers(ab);
  csv.field("diverged");
  csv.end_row();
  EXPECT_EQ(csv.take(), "t,a,b,verdict\n0,2.5,-3,converged\n20,2.5,-3,diverged\n");
}

TEST(CsvText, NonFiniteValuesAreWrittenAsTheirNames) {
  emff::io::CsvText csv("x", 3, 1);
  for (const double v : {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                         std::numeric_limits<double>::quiet_NaN()}) {
    csv.number(v);
    csv.end_row();
  }
  EXPECT_EQ(csv.take(), "x\ninf\n-inf\nnan\n");
}

}  // namespace
