#include "sedpack/io/series.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string_view>

#include "sedpack/io/atomic_file.hpp"
#include "sedpack/io/csv_text.hpp"
#include "sedpack/io/input_error.hpp"

namespace sedpack {

SeriesWriter::SeriesWriter(std::filesystem::path path, std::vector<std::string> columns,
                           bool resume, double resume_time)
    : path_(std::move(path)), columns_(std::move(columns)) {
  if (columns_.empty()) throw std::invalid_argument("SeriesWriter: no columns");
  const std::string header = fmt::format("{}", fmt::join(columns_, ","));
  const std::string file = path_.string();

  bool fresh = true;
  if (resume && std::filesystem::exists(path_)) {
    const std::string text = csv::read_file_text(file);
    const std::vector<std::string_view> lines = csv::split_lines(text);
    if (!lines.empty()) {
      fresh = false;
      if (csv::trim(lines[0]) != header) {
        throw InputError(
            fmt::format("{}:1: column '{}': header '{}' does not match the expected columns '{}'",
                        file, columns_[0], csv::trim(lines[0]), header));
      }
      std::size_t tcol = 0;
      for (std::size_t c = 0; c < columns_.size(); ++c) {
        if (columns_[c] == "t") tcol = c;
      }
      // Keep rows while they are complete and not later than the checkpoint. Times increase
      // down the file, so the first later (or malformed) row ends what is kept.
      std::string kept(lines[0]);
      kept += '\n';
      for (std::size_t li = 1; li < lines.size(); ++li) {
        const std::vector<std::string_view> f = csv::split(lines[li]);
        if (f.size() != columns_.size()) break;
        const auto t = csv::parse_double(f[tcol]);
        if (!t || !(*t <= resume_time)) break;
        kept.append(lines[li]);
        kept += '\n';
      }
      write_file_atomically(path_, [&](std::ostream& os) { os << kept; });
    }
  }

  if (fresh) {
    write_file_atomically(path_, [&](std::ostream& os) { os << header << '\n'; });
  }
  os_.open(path_, std::ios::binary | std::ios::app);
  if (!os_) throw std::runtime_error(fmt::format("cannot open '{}' for appending", file));
}

void SeriesWriter::row(std::span<const double> values) {
  if (values.size() != columns_.size()) {
    throw std::invalid_argument(fmt::format("SeriesWriter::row: {} values for {} columns of '{}'",
                                            values.size(), columns_.size(), path_.string()));
  }
  line_.clear();
  for (std::size_t c = 0; c < values.size(); ++c) {
    if (c) line_ += ',';
    if (!std::isnan(values[c])) csv::append_double(line_, values[c]);
  }
  line_ += '\n';
  os_.write(line_.data(), static_cast<std::streamsize>(line_.size()));
  os_.flush();
  if (!os_) throw std::runtime_error(fmt::format("write to '{}' failed", path_.string()));
}

}  // namespace sedpack
