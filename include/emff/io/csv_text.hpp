#pragma once
/// The text of a numeric CSV table, built row by row: each number is the shortest decimal that reads back as exactly
/// the same double (std::to_chars, round trip), so a reader recovers every bit. The time series of a run are the
/// largest outputs emff writes (a 10 h paper run: 1801 rows of 70 numbers); formatting them with std::to_chars into
/// a buffer reserved once is about ten times faster than one fmt::format call per number (docs/performance.md).
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <string_view>

namespace emff::io {

class CsvText {
 public:
  /// `header` is the first line without its newline; `rows` and `columns` size the buffer (a hint, not a limit).
  CsvText(std::string_view header, std::size_t rows, std::size_t columns);

  /// Appends one number to the current row, after a comma unless it is the row's first.
  void number(double value);
  /// Appends each of `values` in turn.
  void numbers(std::span<const double> values);
  /// Appends a field as text, e.g. a verdict or a name (the caller quotes it if it may hold a comma).
  void field(std::string_view text);
  /// Ends the current row.
  void end_row();

  /// The finished table; the object is empty afterwards.
  std::string take();

 private:
  void separate();
  /// Makes room for `extra` more characters.
  void reserve_more(std::size_t extra);
  // An uninitialized buffer written in place: std::to_chars writes straight into it, with no per-number string
  // bookkeeping (a std::string's append costs more than the conversion itself).
  std::unique_ptr<char[]> buffer_;
  std::size_t capacity_ = 0, used_ = 0;
  bool row_started_ = false;
};

}  // namespace emff::io
