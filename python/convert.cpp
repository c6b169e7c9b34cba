// Python <-> the library's values for the module (convert.hpp).
#include "convert.hpp"

#include <omp.h>

#include <cmath>
#include <map>
#include <optional>
#include <vector>

#include <ringjump/sim/io/json_reader.hpp>
#include <ringjump/sim/model/limits.hpp>

namespace ringjump::python {

namespace {

// The ring's keywords: the command line's flags without their dashes (ring.hpp).
const std::map<std::string, std::optional<double> RingDescription::*>& ring_keywords() {
    static const std::map<std::string, std::optional<double> RingDescription::*> keywords = {
        {"diameter", &RingDescription::diameter_m},
        {"mass", &RingDescription::mass_kg},
        {"flexural_rigidity", &RingDescription::flexural_rigidity_Nm2},
        {"youngs_modulus", &RingDescription::youngs_modulus_Pa},
        {"width", &RingDescription::width_m},
        {"thickness", &RingDescription::thickness_m},
        {"yield_strain", &RingDescription::yield_strain},
        {"yield_stress", &RingDescription::yield_stress_Pa}};
    return keywords;
}

double number_keyword(const std::string& name, const py::handle& value) {
    try {
        return value.cast<double>();
    } catch (const py::cast_error&) {
        throw InputError(name + ": " + std::string(py::str(py::repr(value))) + " is not a number");
    }
}

}  // namespace

nlohmann::json json_from_python(const py::handle& value, const std::string& where) {
    std::string text;
    try {
        // numpy arrays and scalars become lists and numbers; anything else is refused.
        const py::cpp_function as_python([](const py::object& o) -> py::object {
            if (py::hasattr(o, "tolist")) return o.attr("tolist")();
            throw py::type_error(std::string(py::str(py::type::of(o).attr("__name__"))) + " is not JSON");
        });
        text = py::module_::import("json").attr("dumps")(value, py::arg("default") = as_python,
                                                         py::arg("allow_nan") = false).cast<std::string>();
    } catch (const py::error_already_set& e) {
        throw InputError(where + ": cannot be read as JSON: " + std::string(e.what()));
    }
    return parse_json_strict(text, where);
}

std::string columns_as_csv(const py::object& data) {
    if (!py::hasattr(data, "items"))
        throw InputError("data: expected None, a CSV file, or columns (a dict of sequences or a DataFrame)");
    std::vector<std::string> names;
    std::vector<std::vector<std::string>> cells;
    std::size_t length = 0;
    for (const py::handle& item : data.attr("items")()) {
        const py::tuple pair = item.cast<py::tuple>();
        const std::string name = py::str(pair[0]);
        if (name.find_first_of(",\"\n\r") != std::string::npos)
            throw InputError("data: column name '" + name + "' holds a comma, quote or line break");
        std::vector<std::string> column;
        for (const py::handle& value : py::iter(pair[1])) {
            std::string cell;
            if (value.is_none()) cell = "";
            else if (py::isinstance<py::str>(value)) cell = value.cast<std::string>();
            else if (!py::isinstance<py::bool_>(value) && py::hasattr(value, "__index__"))
                cell = py::str(py::module_::import("operator").attr("index")(value));  // int, numpy int
            else {
                double number = 0;
                try {
                    number = value.cast<double>();
                } catch (const py::cast_error&) {
                    throw InputError("data: column " + name + ": " + std::string(py::str(py::repr(value))) +
                                     " is not a number or a name");
                }
                // NaN is pandas' empty cell; a number keeps all its digits.
                cell = std::isnan(number) ? "" : std::string(py::str(py::repr(py::float_(number))));
            }
            if (cell.find_first_of(",\"\n\r") != std::string::npos)
                throw InputError("data: column " + name + ": '" + cell + "' holds a comma, quote or line break");
            column.push_back(cell);
        }
        if (!names.empty() && column.size() != length)
            throw InputError("data: column " + name + " has " + std::to_string(column.size()) +
                             " values, column " + names[0] + " " + std::to_string(length));
        length = column.size();
        names.push_back(name);
        cells.push_back(std::move(column));
    }
    if (names.empty()) throw InputError("data: no columns");
    std::string text;
    for (std::size_t c = 0; c < names.size(); ++c) text += (c ? "," : "") + names[c];
    text += "\n";
    for (std::size_t r = 0; r < length; ++r) {
        for (std::size_t c = 0; c < names.size(); ++c) text += (c ? "," : "") + cells[c][r];
        text += "\n";
    }
    return text;
}

py::array_t<double> points_array(const Points& x) {
    py::array_t<double> a({static_cast<py::ssize_t>(x.cols()), static_cast<py::ssize_t>(2)});
    auto m = a.mutable_unchecked<2>();
    for (Eigen::Index k = 0; k < x.cols(); ++k) m(k, 0) = x(0, k), m(k, 1) = x(1, k);
    return a;
}

RingDescription ring_argument(const py::handle& value) {
    if (py::isinstance<py::str>(value)) return read_ring_argument(value.cast<std::string>());
    if (py::isinstance<py::dict>(value)) return parse_ring(json_from_python(value, "ring"), "ring=");
    throw InputError("ring: expected a preset name, a ring file (.json) or a dict");
}

ChosenConstants constants_from(const py::dict& kw, const RingDescription& problem_ring) {
    std::string path;
    std::map<std::string, double> overrides;
    RingDescription ring, parts;
    for (const auto& [key, value] : kw) {
        const std::string name = py::str(key);
        if (name == "constants") {
            if (!py::isinstance<py::str>(value)) throw InputError("constants: expected the path of a constants file");
            path = value.cast<std::string>();
        } else if (name == "ring") {
            ring = ring_argument(value);
        } else if (name == "segments" || name == "payloads") {
            // A non-uniform ring's parts, as in a "ring" section (ring.hpp).
            const RingDescription given = parse_ring(nlohmann::json{{name, json_from_python(value, name)}}, name + "=");
            if (given.segments) parts.segments = given.segments;
            if (given.payloads) parts.payloads = given.payloads;
        } else if (const auto field = ring_keywords().find(name); field != ring_keywords().end()) {
            parts.*(field->second) = number_keyword(name, value);
        } else {
            overrides[name] = number_keyword(name, value);
        }
    }
    return choose_constants(path, overrides, problem_ring, ring_over(ring, parts));
}

void require_threads(int threads) {
    if (threads < 0) throw InputError("threads " + std::to_string(threads) + ": must be 0 (all cores) or more");
}

ThreadCount::ThreadCount(int threads) : before_(omp_get_max_threads()) {
    if (threads > 0) omp_set_num_threads(capped_threads(threads));
}

ThreadCount::~ThreadCount() { omp_set_num_threads(before_); }

}  // namespace ringjump::python
