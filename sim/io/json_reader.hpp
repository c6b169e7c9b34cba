// Typed, strict reading of JSON problem files: errors that name the source and the key path for
// a malformed file, a duplicate or unknown key, a wrong type or a number out of range.
#pragma once

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/input_file.hpp>

namespace ringjump {

namespace detail {

// nlohmann's DOM builder with a check that no object holds a key twice (nlohmann keeps the last
// silently): the event handlers are found by the parser at compile time, so these hide the base's.
class StrictSax : public nlohmann::detail::json_sax_dom_parser<nlohmann::json> {
    using Base = nlohmann::detail::json_sax_dom_parser<nlohmann::json>;
    struct Frame {
        bool array = false;
        std::size_t index = 0;
        std::set<std::string> keys;
        std::string path, last_key;
    };
    std::vector<Frame> frames_;
    std::string where_;

    std::string child_path() const {
        if (frames_.empty()) return "(top)";
        const Frame& f = frames_.back();
        if (f.array) return f.path + "[" + std::to_string(f.index) + "]";
        return f.path.empty() ? f.last_key : f.path + "." + f.last_key;
    }
    void value_done() {
        if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
    }
    void open(bool array) {
        Frame f;
        f.array = array;
        f.path = frames_.empty() ? "" : child_path();
        frames_.push_back(std::move(f));
    }
    void close() {
        frames_.pop_back();
        value_done();
    }

public:
    StrictSax(nlohmann::json& result, std::string where) : Base(result, true), where_(std::move(where)) {}

    bool null() { value_done(); return Base::null(); }
    bool boolean(bool v) { value_done(); return Base::boolean(v); }
    bool number_integer(number_integer_t v) { value_done(); return Base::number_integer(v); }
    bool number_unsigned(number_unsigned_t v) { value_done(); return Base::number_unsigned(v); }
    bool number_float(number_float_t v, const string_t& s) { value_done(); return Base::number_float(v, s); }
    bool string(string_t& v) { value_done(); return Base::string(v); }
    bool binary(binary_t& v) { value_done(); return Base::binary(v); }
    bool start_object(std::size_t n) { open(false); return Base::start_object(n); }
    bool end_object() { close(); return Base::end_object(); }
    bool start_array(std::size_t n) { open(true); return Base::start_array(n); }
    bool end_array() { close(); return Base::end_array(); }
    bool key(string_t& k) {
        Frame& f = frames_.back();
        f.last_key = k;
        if (!f.keys.insert(k).second)
            throw InputError(where_ + ": " + child_path() + ": duplicate key (each key once)");
        return Base::key(k);
    }
};

// nlohmann's message without its "[json.exception.parse_error.101] " tag.
inline std::string plain_json_message(const std::exception& e) {
    std::string text = e.what();
    if (text.rfind("[json.exception.", 0) == 0)
        if (const auto close = text.find("] "); close != std::string::npos) text = text.substr(close + 2);
    return text;
}

}  // namespace detail

// Parses JSON text strictly: one value, nothing after it but white space, no NUL byte, no key
// twice, every number finite (1e400 is refused). InputError naming `where` (and the line and column).
inline nlohmann::json parse_json_strict(const std::string& text, const std::string& where) {
    // nlohmann's lexer takes a NUL for the end of the input, so anything after one (garbage, a
    // second document) would be ignored: refused here, wherever it is.
    if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
        const std::size_t line_start = text.rfind('\n', nul);
        const std::size_t line = 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + nul, '\n'));
        const std::size_t column = nul - (line_start == std::string::npos ? 0 : line_start + 1) + 1;
        throw InputError(where + ": not valid JSON: a NUL byte at line " + std::to_string(line) + ", column " +
                         std::to_string(column) + " (a text file has none)");
    }
    nlohmann::json result;
    detail::StrictSax sax(result, where);
    try {
        nlohmann::json::sax_parse(text, &sax);
    } catch (const nlohmann::json::exception& e) {
        throw InputError(where + ": not valid JSON: " + detail::plain_json_message(e));
    }
    return result;
}

// Whether x is a whole number an int holds: the cast of any other double is undefined.
inline bool is_whole_int(double x) {
    return x >= std::numeric_limits<int>::min() && x <= std::numeric_limits<int>::max() &&
           x == std::trunc(x);
}

struct JsonReader {
    using Json = nlohmann::json;
    std::string where;  // the source, first in every message

    [[noreturn]] void fail(const std::string& path, const std::string& what) const {
        throw InputError(where + ": " + path + ": " + what);
    }
    static std::string join(const std::string& path, const char* key) {
        return path == "(top)" || path.empty() ? std::string(key) : path + "." + key;
    }
    const Json& object(const Json& value, const std::string& path) const {
        if (!value.is_object()) fail(path, "expected an object, found " + brief(value));
        return value;
    }
    const Json& array(const Json& value, const std::string& path) const {
        if (!value.is_array()) fail(path, "expected an array, found " + brief(value));
        return value;
    }
    // Refuses any key of `value` (an object) not in `known`: a misspelt key is never ignored.
    void only_keys(const Json& value, const std::string& path,
                   std::initializer_list<const char*> known) const {
        object(value, path);
        for (const auto& [key, item] : value.items()) {
            bool found = false;
            for (const char* k : known) found = found || key == k;
            if (!found) {
                std::string list;
                for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
                fail(join(path, key.c_str()), "unknown key (known here: " + list + ")");
            }
        }
    }
    const Json& member(const Json& value, const std::string& path, const char* key) const {
        object(value, path);
        const auto it = value.find(key);
        if (it == value.end()) fail(path, std::string("missing key '") + key + "'");
        return *it;
    }
    double number(const Json& value, const std::string& path) const {
        if (!value.is_number()) fail(path, "expected a number, found " + brief(value));
        const double x = value.get<double>();
        if (!std::isfinite(x)) fail(path, "expected a finite number");
        return x;
    }
    double number(const Json& object, const std::string& path, const char* key,
                  double fallback) const {
        if (!object.contains(key)) return fallback;
        return number(object.at(key), join(path, key));
    }
    // A number in [low, high] (`rule` says so in words when it is not).
    double number_in(const Json& value, const std::string& path, double low, double high,
                     const std::string& rule) const {
        const double x = number(value, path);
        if (!(x >= low && x <= high)) fail(path, readable(x) + " is out of range: " + rule);
        return x;
    }
    long whole(const Json& value, const std::string& path) const {
        const double x = number(value, path);
        // Checked before the cast: a double beyond long's range does not convert.
        if (!(std::abs(x) < 9e15) || x != std::floor(x))
            fail(path, "expected a whole number, found " + readable(x));
        return static_cast<long>(x);
    }
    long whole_in(const Json& value, const std::string& path, long low, long high) const {
        const long x = whole(value, path);
        if (x < low || x > high)
            fail(path, std::to_string(x) + " is out of range: must be from " + std::to_string(low) +
                           " to " + std::to_string(high));
        return x;
    }
    std::string text(const Json& value, const std::string& path) const {
        if (!value.is_string()) fail(path, "expected a string, found " + brief(value));
        return value.get<std::string>();
    }
    bool flag(const Json& value, const std::string& path) const {
        if (!value.is_boolean()) fail(path, "expected true or false, found " + brief(value));
        return value.get<bool>();
    }
    std::vector<double> numbers(const Json& value, const std::string& path) const {
        if (!value.is_array()) fail(path, "expected an array of numbers, found " + brief(value));
        std::vector<double> out;
        for (std::size_t i = 0; i < value.size(); ++i)
            out.push_back(number(value[i], path + "[" + std::to_string(i) + "]"));
        return out;
    }
    // A value as a user can read it: short, its type named for anything but a number.
    static std::string brief(const Json& value) {
        std::string text = value.dump();
        if (text.size() > 40) text = text.substr(0, 37) + "...";
        const char* kind = value.is_object() ? "an object " : value.is_array() ? "an array "
                           : "";
        return kind + text;
    }
    static std::string readable(double x) {
        std::ostringstream out;
        out.precision(6);
        out << x;
        return out.str();
    }
};

// Reads a JSON file strictly (parse_json_strict); InputError naming the file when it cannot be
// opened, is a folder, or is not valid.
inline nlohmann::json read_json_file(const std::string& path) {
    return parse_json_strict(read_text_file(path, "JSON"), path);
}

}  // namespace ringjump
