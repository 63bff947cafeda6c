#include "emff/io/csv_text.hpp"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <stdexcept>
#include <system_error>

namespace emff::io {
namespace {
// Any double's shortest round-trip text and its comma fit in 25 characters ("-2.2250738585072014e-308,").
constexpr std::size_t kNumberRoom = 32;
}  // namespace

CsvText::CsvText(std::string_view header, std::size_t rows, std::size_t columns) {
  reserve_more(header.size() + 1 + rows * (columns * 24 + 1));
  std::memcpy(buffer_.get(), header.data(), header.size());
  used_ = header.size();
  buffer_[used_++] = '\n';
}

void CsvText::reserve_more(std::size_t extra) {
  if (capacity_ - used_ >= extra) return;
  const std::size_t capacity = std::max(2 * capacity_, used_ + extra + kNumberRoom);
  auto grown = std::make_unique_for_overwrite<char[]>(capacity);
  if (used_ > 0) std::memcpy(grown.get(), buffer_.get(), used_);
  buffer_ = std::move(grown);
  capacity_ = capacity;
}

void CsvText::separate() {
  if (row_started_) buffer_[used_++] = ',';
  row_started_ = true;
}

void CsvText::number(double value) {
  reserve_more(kNumberRoom);
  separate();
  char* const begin = buffer_.get() + used_;
  const std::to_chars_result written = std::to_chars(begin, buffer_.get() + capacity_, value);
  if (written.ec != std::errc()) throw std::logic_error("emff::io::CsvText: no room for a number");
  used_ += static_cast<std::size_t>(written.ptr - begin);
}

void CsvText::numbers(std::span<const double> values) {
  for (const double v : values) number(v);
}

void CsvText::field(std::string_view text) {
  reserve_more(text.size() + 1);
  separate();
  std::memcpy(buffer_.get() + used_, text.data(), text.size());
  used_ += text.size();
}

void CsvText::end_row() {
  reserve_more(1);
  buffer_[used_++] = '\n';
  row_started_ = false;
}

std::string CsvText::take() {
  std::string text(buffer_.get(), used_);
  buffer_.reset();
  capacity_ = used_ = 0;
  row_started_ = false;
  return text;
}

}  // namespace emff::io
