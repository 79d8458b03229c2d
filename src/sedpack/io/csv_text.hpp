// Small text helpers shared by the CSV readers and writers of sedpack/io. Not a general CSV
// library: sedpack's files hold numbers only, so there is no quoting; fields are separated by
// commas and surrounding blanks are ignored.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace sedpack::csv {

/// Removes leading and trailing spaces, tabs and carriage returns.
[[nodiscard]] std::string_view trim(std::string_view s);

/// Splits one line at commas into trimmed fields (an empty line gives one empty field).
[[nodiscard]] std::vector<std::string_view> split(std::string_view line);

/// Parses the whole (trimmed) field as a double; nullopt if it is not a number or has trailing
/// characters. "inf" and "nan" parse (the caller decides whether non-finite values are allowed).
/// A single leading '+' is accepted, as hand-edited files often have one.
[[nodiscard]] std::optional<double> parse_double(std::string_view field);

/// Parses the whole field as a signed 64-bit integer (no fraction, no exponent).
[[nodiscard]] std::optional<std::int64_t> parse_int(std::string_view field);

/// Shortest text that reads back as the identical double ("{:.17g}"); NaN is written as "nan".
[[nodiscard]] std::string format_double(double v);

/// Appends format_double(v) to out (no per-call allocation once out has grown).
void append_double(std::string& out, double v);

/// Reads a whole file into memory; throws InputError "FILE: cannot open ..." if it cannot, and
/// "FILE: N bytes, more than ..." (before reading) when it is larger than `max_bytes`.
[[nodiscard]] std::string read_file_text(const std::string& path,
                                         std::uint64_t max_bytes = ~std::uint64_t{0});

/// The text without a leading UTF-8 byte order mark (EF BB BF), which some editors and
/// spreadsheet programs write at the start of a CSV file; other text is returned unchanged.
[[nodiscard]] std::string_view strip_bom(std::string_view text);

/// Splits text into lines ('\n' separated, a trailing '\r' removed). A final line without a
/// newline is kept; the empty piece after a final newline is not.
[[nodiscard]] std::vector<std::string_view> split_lines(std::string_view text);

}  // namespace sedpack::csv
