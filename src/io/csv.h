#pragma once
// The CSV pieces the readers share (private to src/io).
#include <sstream>
#include <string>
#include <vector>

namespace rabrl::io {

// Fields of one line split at commas, each trimmed of blanks; a trailing comma gives an empty
// last field.
std::vector<std::string> SplitCsvLine(const std::string& line);
// A line to skip: blank or a `#` comment.
bool IsBlankOrComment(const std::string& line);

// A CSV file with a header line (blank and `#` lines skipped anywhere), read row by row; errors
// name the file and line.
class CsvTable {
 public:
  explicit CsvTable(const std::string& path);
  // The column's index in the header, or -1.
  int column(const std::string& name) const;
  // "path:line" of the header (for a header error).
  std::string header_place() const;
  std::size_t num_columns() const { return header_.size(); }
  // The next row's fields and "path:line"; false at the end. Throws Error when a row's field
  // count differs from the header's.
  bool Next(std::vector<std::string>* fields, std::string* where);

 private:
  std::string path_;
  std::istringstream in_;
  std::vector<std::string> header_;
  int lineno_ = 0, header_line_ = 0;
};

}  // namespace rabrl::io
