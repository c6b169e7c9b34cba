#include <ringjump/sim/io/shape_files.hpp>

#include <iomanip>
#include <sstream>
#include <vector>

#include <ringjump/sim/io/csv.hpp>
#include <ringjump/sim/io/output.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/model/limits.hpp>

namespace ringjump {

Points read_coordinates_csv(const std::string& path, int max_points, const std::string& limit_name) {
    const std::vector<CsvRow> rows =
        read_csv_file(path, static_cast<std::size_t>(max_points) + 1, limit_name);
    std::vector<Eigen::Vector2d> points;
    points.reserve(rows.size());
    bool header = false;
    for (const CsvRow& row : rows) {
        if (row.comment) continue;
        auto where = [&] { return path + ":" + std::to_string(row.line); };
        auto line = [&] {
            std::string text;
            for (const std::string& f : row.fields) text += (text.empty() ? "" : ",") + f;
            return text;
        };
        if (!header) {
            if (row.fields.size() != 2 || trim_blanks(row.fields[0]) != "x" ||
                trim_blanks(row.fields[1]) != "y")
                throw InputError(where() + ": expected the header 'x,y', found '" + line() + "'");
            header = true;
            continue;
        }
        if (row.fields.size() != 2)
            throw InputError(where() + ": expected two numbers 'x,y', found '" + line() + "'");
        const auto xv = parse_finite_number(row.fields[0]), yv = parse_finite_number(row.fields[1]);
        if (!xv || !yv) throw InputError(where() + ": '" + line() + "' is not a pair of finite numbers");
        points.emplace_back(*xv, *yv);
    }
    if (!header) throw InputError(path + ": empty file, expected a header 'x,y'");
    if (points.size() > static_cast<std::size_t>(max_points))
        throw InputError(path + ": " + std::to_string(points.size()) + " points, above " + limit_name);
    Points x(2, static_cast<Eigen::Index>(points.size()));
    for (std::size_t j = 0; j < points.size(); ++j) x.col(static_cast<Eigen::Index>(j)) = points[j];
    return x;
}

Points read_shape_csv(const std::string& path) {
    const Points x = read_coordinates_csv(
        path, kMaxParticles,
        "the limit of " + std::to_string(kMaxParticles) + " particles (an outline of more points: --resample)");
    if (x.cols() < 8)
        throw InputError(path + ": " + std::to_string(x.cols()) + " particles; a ring needs at least 8");
    return x;
}

Points read_outline_points(const std::string& path) {
    return read_coordinates_csv(path, kMaxOutlinePoints, "the limit of " + std::to_string(kMaxOutlinePoints) + " points");
}

Outline read_outline_csv(const std::string& path, const std::string& units) {
    const double factor = metres_per_unit(units, path);
    return clean_outline(read_outline_points(path), factor, path);
}

void write_shape_csv(const std::string& path, const Points& x) {
    std::ostringstream out;
    out << "x,y\n" << std::setprecision(17);
    for (int j = 0; j < x.cols(); ++j) out << x(0, j) << ',' << x(1, j) << '\n';
    write_file_atomically(path, out.str());
}

}  // namespace ringjump
