// Typed reading of JSON problem files, with errors that name the source and the key path.
#pragma once

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "errors.hpp"

namespace ringjump {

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
    const Json& member(const Json& object, const std::string& path, const char* key) const {
        if (!object.is_object()) fail(path, "expected an object");
        const auto it = object.find(key);
        if (it == object.end()) fail(path, std::string("missing key '") + key + "'");
        return *it;
    }
    double number(const Json& value, const std::string& path) const {
        if (!value.is_number()) fail(path, "expected a number, found " + value.dump());
        return value.get<double>();
    }
    double number(const Json& object, const std::string& path, const char* key,
                  double fallback) const {
        if (!object.contains(key)) return fallback;
        return number(object.at(key), path + "." + key);
    }
    long whole(const Json& value, const std::string& path) const {
        const double x = number(value, path);
        // Within +-2^62 first: casting a larger double to long is undefined.
        if (!(std::fabs(x) < 0x1p62) || x != std::trunc(x)) fail(path, "expected a whole number");
        return static_cast<long>(x);
    }
    std::string text(const Json& value, const std::string& path) const {
        if (!value.is_string()) fail(path, "expected a string, found " + value.dump());
        return value.get<std::string>();
    }
    std::vector<double> numbers(const Json& value, const std::string& path) const {
        if (!value.is_array()) fail(path, "expected an array of numbers");
        std::vector<double> out;
        for (std::size_t i = 0; i < value.size(); ++i)
            out.push_back(number(value[i], path + "[" + std::to_string(i) + "]"));
        return out;
    }
};

// Reads a JSON file; InputError naming the file when it cannot be opened or parsed.
inline nlohmann::json read_json_file(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw InputError("cannot open file '" + path + "'");
    try {
        return nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {  // also out_of_range: a number like 1e400
        throw InputError(path + ": not valid JSON: " + e.what());
    }
}

}  // namespace ringjump
