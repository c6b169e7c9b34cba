// Reading CSV files as they come from spreadsheets and clusters: a UTF-8 byte-order mark,
// CRLF or LF line ends, quoted fields ("a, b", "say ""x"""), '#' comment lines; and numbers
// read strictly (all of the field, finite). Errors name the file and line.
#pragma once

#include <charconv>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/input_file.hpp>

namespace ringjump {

struct CsvRow {
    int line = 0;                     // 1-based, where the row starts
    bool comment = false;             // a '#' line: `text` holds it, `fields` is empty
    std::string text;
    std::vector<std::string> fields;  // unquoted, not trimmed
};

inline std::string trim_blanks(const std::string& s) {
    const auto first = s.find_first_not_of(" \t");
    if (first == std::string::npos) return {};
    return s.substr(first, s.find_last_not_of(" \t") - first + 1);
}

// Splits CSV text into rows (blank lines skipped). `max_rows` data rows at most: one more is an
// InputError naming the limit (`limit_name`), so an absurd file is refused before it is held.
inline std::vector<CsvRow> parse_csv(const std::string& input, const std::string& where,
                                     std::size_t max_rows, const std::string& limit_name) {
    std::string_view text(input);
    if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte-order mark
    std::vector<CsvRow> rows;
    std::size_t data_rows = 0;
    int line = 1;
    std::size_t i = 0;
    while (i < text.size()) {
        CsvRow row;
        row.line = line;
        if (text[i] == '#') {  // a comment line
            const std::size_t end = text.find('\n', i);
            row.comment = true;
            row.text = std::string(text.substr(i, (end == std::string_view::npos ? text.size() : end) - i));
            if (!row.text.empty() && row.text.back() == '\r') row.text.pop_back();
            rows.push_back(std::move(row));
            i = end == std::string_view::npos ? text.size() : end + 1;
            ++line;
            continue;
        }
        std::string field;
        bool quoted = false, was_quoted = false, ended = false;
        while (i < text.size() && !ended) {
            const char c = text[i];
            if (quoted) {
                if (c == '"') {
                    if (i + 1 < text.size() && text[i + 1] == '"') {
                        field += '"';
                        i += 2;
                        continue;
                    }
                    quoted = false;
                } else {
                    if (c == '\n') ++line;
                    field += c;
                }
                ++i;
                continue;
            }
            if (c == '"' && trim_blanks(field).empty()) {
                quoted = was_quoted = true;
                field.clear();
            } else if (c == ',') {
                row.fields.push_back(std::move(field));
                field.clear();
                was_quoted = false;
            } else if (c == '\n' || (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n')) {
                ended = true;
                if (c == '\r') ++i;
            } else if (c == '\r') {
                ended = true;  // a lone CR (old Mac files) ends the line too
            } else {
                if (was_quoted && c != ' ' && c != '\t')
                    throw InputError(where + ":" + std::to_string(line) +
                                     ": text after a closing quote in a field");
                if (!was_quoted) field += c;
            }
            ++i;
        }
        if (quoted)
            throw InputError(where + ":" + std::to_string(row.line) +
                             ": a quoted field is not closed before the end of the file");
        row.fields.push_back(std::move(field));
        ++line;
        const bool blank = row.fields.size() == 1 && trim_blanks(row.fields[0]).empty() && !was_quoted;
        if (blank) continue;
        if (++data_rows > max_rows)
            throw InputError(where + ":" + std::to_string(row.line) + ": more than " +
                             std::to_string(max_rows) + " rows (" + limit_name + ")");
        rows.push_back(std::move(row));
    }
    return rows;
}

// Reads and splits a CSV file (parse_csv); InputError when it cannot be opened or is a folder.
inline std::vector<CsvRow> read_csv_file(const std::string& path, std::size_t max_rows,
                                         const std::string& limit_name) {
    return parse_csv(read_text_file(path, "CSV"), path, max_rows, limit_name);
}

// The whole field (blanks around it allowed) as a finite number, else nothing: no trailing
// characters, no NaN or infinity, nothing beyond the range of a double.
inline std::optional<double> parse_finite_number(const std::string& field) {
    std::string s = trim_blanks(field);
    if (!s.empty() && s[0] == '+') s.erase(0, 1);
    if (s.empty()) return std::nullopt;
    double value = 0;
    const auto [end, error] = std::from_chars(s.data(), s.data() + s.size(), value);
    if (error != std::errc() || end != s.data() + s.size() || !std::isfinite(value)) return std::nullopt;
    return value;
}

// A field as a CSV writer must give it: quoted when it holds a comma, a quote or a line end.
inline std::string csv_field(const std::string& text) {
    if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
    std::string out = "\"";
    for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
}

}  // namespace ringjump
