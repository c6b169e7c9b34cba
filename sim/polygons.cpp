// Rings as polygons (shapes.hpp): from bending angles, placed on the ground, the oval, and
// traced shapes read, checked and written.
#include "shapes.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "constraints.hpp"
#include "csv.hpp"
#include "errors.hpp"
#include "geometry.hpp"
#include "limits.hpp"
#include "output.hpp"

namespace ringjump {

Points ring_from_bending_angles(const Model& model, const Eigen::VectorXd& theta) {
    const int n = model.particles;
    Points x(2, n);
    // Edge j leaves particle j at direction psi_j; psi_0 = half the turning at particle 0.
    double direction = 0.5 * (model.rest_turning_rad + theta(0));
    x.col(0).setZero();
    for (int j = 1; j < n; ++j) {
        x.col(j) = x.col(j - 1) +
                   model.edge_length_m * Eigen::Vector2d(std::cos(direction), std::sin(direction));
        direction += model.rest_turning_rad + theta(j);
    }
    return x;
}

void place_on_ground(Points& x) {
    const double lowest = x.row(1).minCoeff();
    const double centre = x.row(0).mean();
    x.row(1).array() -= lowest;
    x.row(0).array() -= centre;
}

namespace {

std::string readable_number(double x) {
    std::ostringstream out;
    out << std::setprecision(6) << x;
    return out.str();
}

}  // namespace

Points oval_shape(const Model& model, double stored_energy_J, std::optional<double> self_gap_m) {
    if (!(stored_energy_J >= 0) || !std::isfinite(stored_energy_J))
        throw InputError("stored energy " + readable_number(stored_energy_J) +
                         " J must be finite and non-negative");

    if (stored_energy_J == 0) {  // the circle itself
        Points x = ring_from_bending_angles(model, Eigen::VectorXd::Zero(model.particles));
        place_on_ground(x);
        return x;
    }
    ShapeSpec spec;
    spec.profile.basis = CurvatureProfile::Basis::fourier;
    spec.profile.cosines = {-1.0};  // theta_j = -a cos(4 pi j / N)
    spec.profile.sines = {0.0};
    spec.stored_energy_J = stored_energy_J;
    spec.self_gap_m = self_gap_m;
    std::ostringstream what;
    what << "the oval at " << stored_energy_J << " J";
    return make_shape(model, spec, what.str());
}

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

void require_clear_of_itself(const Points& x, double self_gap_m, const std::string& what) {
    const double nearest = min_self_distance(x, self_neighbour_arc(self_gap_m));
    if (nearest < self_gap_m) {
        std::ostringstream out;
        out << what << " comes within " << nearest * 1e3 << " mm of itself (needs at least "
            << self_gap_m * 1e3 << " mm: the strip's thickness plus a margin)";
        throw InputError(out.str());
    }
}

Points project_onto_edge_lengths(const Model& model, const Points& raw, const std::string& source) {
    // Least-distance projection onto exact edge lengths: SHAKE from the raw points.
    Points x = raw;
    EdgeConstraints constraints;
    constraints.factorize(model, raw);
    Eigen::VectorXd multipliers;
    if (!constraints.project_positions(model, x, multipliers, 1e-14))
        throw InputError(source + ": cannot be brought to equal edge lengths");
    return x;
}

Points prepare_traced_shape(const Model& model, const Points& raw, const std::string& source,
                            double edge_tolerance, std::optional<double> self_gap_m) {
    if (raw.cols() != model.particles)
        throw InputError(source + ": has " + std::to_string(raw.cols()) +
                         " particles, the model " + std::to_string(model.particles));
    // A perimeter about 1000 times the circumference is an outline in millimetres.
    const double size_ratio = perimeter(raw) / model.circumference_m;
    if (size_ratio > 100 && size_ratio < 1e4) {
        std::ostringstream out;
        out << source << ": its perimeter is " << perimeter(raw) << " m, " << size_ratio
            << " times the ring's circumference pi d = " << model.circumference_m * 1e3
            << " mm: are the coordinates in millimetres? (--units mm)";
        throw InputError(out.str());
    }
    for (int k = 0; k < raw.cols(); ++k) {
        const double ratio = edge(raw, k).norm() / model.edge_length_m;
        if (std::abs(ratio - 1.0) > edge_tolerance) {
            std::ostringstream out;
            out << source << ": edge " << k << " (particles " << k << " to "
                << wrap(k + 1, model.particles) << ") is " << edge(raw, k).norm() * 1e3
                << " mm; every edge must be l = " << model.edge_length_m * 1e3
                << " mm (circumference pi d / N) within " << edge_tolerance * 100
                << " % (an outline of any spacing: --resample)";
            throw InputError(out.str());
        }
    }
    if (signed_area(raw) <= 0)
        throw InputError(source + ": the particles run clockwise; list them counterclockwise "
                                  "(or --resample, which turns an outline round)");
    require_clear_of_itself(raw, self_gap_m.value_or(self_gap_of_strip(model.constants.strip_thickness_m)),
                            source);
    Points x = project_onto_edge_lengths(model, raw, source);
    place_on_ground(x);
    return x;
}

void write_shape_csv(const std::string& path, const Points& x) {
    std::ostringstream out;
    out << "x,y\n" << std::setprecision(17);
    for (int j = 0; j < x.cols(); ++j) out << x(0, j) << ',' << x(1, j) << '\n';
    write_file_atomically(path, out.str());
}

}  // namespace ringjump
