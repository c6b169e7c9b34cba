#include <ringjump/sim/forces/self_contact.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include <ringjump/sim/model/geometry.hpp>

namespace ringjump {

namespace {

// Gauss-Seidel sweeps over the pairs at most, and the change of impulse (relative to the
// largest) below which they stop: pairs share particles only along a line contact, where a
// few sweeps settle it.
constexpr int kMaxSweeps = 30;
constexpr double kSweepTolerance = 1e-10;

struct Closest {
    double weight, distance;
    Eigen::Vector2d normal;
};

Closest closest_on_segment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                           const Eigen::Vector2d& b) {
    const Eigen::Vector2d ab = b - a;
    const double length2 = ab.squaredNorm();
    const double s = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
    const Eigen::Vector2d offset = p - (a + s * ab);
    const double d = offset.norm();
    // A particle exactly on the segment: pushed along the segment's left normal (outwards of
    // a counterclockwise ring's strand), any direction across it being as good.
    const Eigen::Vector2d normal =
        d > 0 ? Eigen::Vector2d(offset / d) : Eigen::Vector2d(ab.y(), -ab.x()).normalized();
    return {s, d, normal};
}

}  // namespace

std::vector<SelfContactPair> near_self_pairs(const Points& x, double thickness_m, double reach_m) {
    const int n = static_cast<int>(x.cols());
    std::vector<SelfContactPair> pairs;
    if (n < 5 || !x.allFinite()) return pairs;
    const SelfNeighbours neighbours(x, self_neighbour_arc(thickness_m));
    // Cells no smaller than reach_m nor than an edge: a segment is entered in each cell its
    // bounding box touches, so a particle within reach_m of it finds it in its own cell or a
    // neighbouring one.
    const double cell = std::max(reach_m, neighbours.longest_edge());
    const double x0 = x.row(0).minCoeff(), y0 = x.row(1).minCoeff();
    const long long columns = static_cast<long long>((x.row(0).maxCoeff() - x0) / cell) + 3;
    auto cell_of = [&](const Eigen::Vector2d& p) {
        return std::pair<long long, long long>(static_cast<long long>((p.x() - x0) / cell) + 1,
                                               static_cast<long long>((p.y() - y0) / cell) + 1);
    };
    std::vector<std::pair<long long, int>> entries;  // (cell key, segment), sorted by key
    entries.reserve(static_cast<std::size_t>(4 * n));
    for (int k = 0; k < n; ++k) {
        const auto [ax, ay] = cell_of(x.col(k));
        const auto [bx, by] = cell_of(x.col(wrap(k + 1, n)));
        for (long long cy = std::min(ay, by); cy <= std::max(ay, by); ++cy)
            for (long long cx = std::min(ax, bx); cx <= std::max(ax, bx); ++cx)
                entries.emplace_back(cy * columns + cx, k);
    }
    std::sort(entries.begin(), entries.end());

    // Farther than the thickness, a pair is a fold only if the strip between them is long
    // enough to turn back at that distance: else it is the strip's own curvature (a fine ring's
    // particle and the segment after next, within a reach that grows with the particles' speed).
    auto apart = [&](int p, int k, double distance) {
        return neighbours.particle_apart(p, k) &&
               (distance <= thickness_m || neighbours.particle_apart(p, k, self_neighbour_arc(distance)));
    };
    std::vector<int> seen(n, -1);
    std::vector<SelfContactPair> found;  // of one particle
    for (int p = 0; p < n; ++p) {
        found.clear();
        const auto [px, py] = cell_of(x.col(p));
        for (long long cy = py - 1; cy <= py + 1; ++cy)
            for (long long cx = px - 1; cx <= px + 1; ++cx) {
                const long long key = cy * columns + cx;
                auto it = std::lower_bound(entries.begin(), entries.end(),
                                           std::pair<long long, int>(key, -1));
                for (; it != entries.end() && it->first == key; ++it) {
                    const int k = it->second;
                    if (seen[k] == p || !neighbours.particle_apart(p, k)) continue;
                    seen[k] = p;
                    const Closest c = closest_on_segment(x.col(p), x.col(k), x.col(wrap(k + 1, n)));
                    if (c.distance < reach_m && apart(p, k, c.distance))
                        found.push_back({p, k, c.weight, c.distance, c.normal});
                }
            }
        // One pair at a vertex: the segment whose closest point is its end gives way to the
        // next one; at its start, to the previous one unless that one ends there too. (The
        // other segment is as near, so it is among the found whenever this one is.)
        for (const SelfContactPair& pair : found) {
            const int next = wrap(pair.segment + 1, n), previous = wrap(pair.segment - 1, n);
            if (pair.weight == 1.0 && apart(p, next, pair.distance_m)) continue;
            if (pair.weight == 0.0 && apart(p, previous, pair.distance_m)) {
                const auto other = std::find_if(found.begin(), found.end(), [&](const SelfContactPair& o) {
                    return o.segment == previous;
                });
                if (other != found.end() && other->weight < 1.0) continue;
            }
            pairs.push_back(pair);
        }
    }
    return pairs;
}

SelfContactLaw self_contact_law(const Model& model, double dt) {
    return {model.particle_mass_kg, dt, model.k_ground, model.b_ground,
            model.constants.strip_thickness_m};
}

double pair_effective_mass(double particle_mass, double weight) {
    return particle_mass / (1.0 + (1.0 - weight) * (1.0 - weight) + weight * weight);
}

double self_contact_impulse(const SelfContactLaw& law, double distance_m, double separation_rate,
                            double effective_mass) {
    const double overlap = law.thickness_m - distance_m, pressed = std::max(overlap, 0.0);
    // P = A - B w+ with A = dt k delta0+ + b (delta0 - delta0+), B = dt b, and w+ = w + P / mu.
    const double a = law.dt * law.k * pressed + law.b * (overlap - pressed), b = law.dt * law.b;
    const double impulse = effective_mass * (a - b * separation_rate) / (effective_mass + b);
    return std::max(impulse, 0.0);
}

double self_contact_energy(const SelfContactLaw& law, const std::vector<SelfContactPair>& pairs) {
    double energy = 0;
    for (const SelfContactPair& pair : pairs) {
        const double overlap = law.thickness_m - pair.distance_m;
        if (overlap > 0) energy += 0.5 * law.k * overlap * overlap;
    }
    return energy;
}

double self_contact_energy(const Model& model, const Points& x) {
    const SelfContactLaw law = self_contact_law(model, 0.0);
    return self_contact_energy(law, near_self_pairs(x, law.thickness_m, law.thickness_m));
}

Eigen::VectorXd separation_rates(const std::vector<SelfContactPair>& pairs, const Points& v) {
    const int n = static_cast<int>(v.cols());
    Eigen::VectorXd rates(static_cast<Eigen::Index>(pairs.size()));
    for (std::size_t i = 0; i < pairs.size(); ++i) {
        const SelfContactPair& pair = pairs[i];
        const double s = pair.weight;
        rates(static_cast<Eigen::Index>(i)) =
            pair.normal.dot(v.col(pair.particle) - (1 - s) * v.col(pair.segment) -
                            s * v.col(wrap(pair.segment + 1, n)));
    }
    return rates;
}

void add_pair_impulses(const std::vector<SelfContactPair>& pairs, const Eigen::VectorXd& P,
                       Points& impulse) {
    const int n = static_cast<int>(impulse.cols());
    for (std::size_t i = 0; i < pairs.size(); ++i) {
        const SelfContactPair& pair = pairs[i];
        const Eigen::Vector2d dp = P(static_cast<Eigen::Index>(i)) * pair.normal;
        impulse.col(pair.particle) += dp;
        impulse.col(pair.segment) -= (1 - pair.weight) * dp;
        impulse.col(wrap(pair.segment + 1, n)) -= pair.weight * dp;
    }
}

Eigen::MatrixXd free_compliance(const std::vector<SelfContactPair>& pairs, int particles,
                                double particle_mass) {
    const Eigen::Index count = static_cast<Eigen::Index>(pairs.size());
    Eigen::MatrixXd compliance(count, count);
    Points unit = Points::Zero(2, particles);
    for (Eigen::Index j = 0; j < count; ++j) {
        unit.setZero();
        add_pair_impulses({pairs[static_cast<std::size_t>(j)]}, Eigen::VectorXd::Ones(1), unit);
        compliance.col(j) = separation_rates(pairs, unit / particle_mass);
    }
    return compliance;
}

Eigen::VectorXd solve_self_contact(const SelfContactLaw& law, const std::vector<SelfContactPair>& pairs,
                                   const Eigen::MatrixXd& compliance, const Eigen::VectorXd& free_rate) {
    const Eigen::Index count = static_cast<Eigen::Index>(pairs.size());
    Eigen::VectorXd P = Eigen::VectorXd::Zero(count);
    for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
        double largest = 0, change = 0;
        for (Eigen::Index i = 0; i < count; ++i) {
            if (!(compliance(i, i) > 0)) continue;  // a pair nothing can move: no impulse
            // The pair's rate with the others' impulses as they stand, without its own.
            const double rate = free_rate(i) + compliance.row(i).dot(P) - compliance(i, i) * P(i);
            const double updated = self_contact_impulse(
                law, pairs[static_cast<std::size_t>(i)].distance_m, rate, 1.0 / compliance(i, i));
            change = std::max(change, std::abs(updated - P(i)));
            largest = std::max(largest, updated);
            P(i) = updated;
        }
        if (change <= kSweepTolerance * largest) break;
    }
    return P;
}

SelfContactStep summarise(const Eigen::VectorXd& P) {
    SelfContactStep step;
    for (Eigen::Index i = 0; i < P.size(); ++i) {
        if (P(i) <= 0) continue;
        ++step.pairs;
        step.impulse_Ns += P(i);
    }
    return step;
}

void SelfContactWatch::observe(const Model& model, const Points& x, const Points& v, double dt) {
    const double t = model.constants.strip_thickness_m;
    double fastest = 0;  // |v_j - v_cog|
    if (dt > 0 && v.cols() == x.cols()) {
        const Eigen::Vector2d mean = v.rowwise().mean();
        for (Eigen::Index j = 0; j < v.cols(); ++j)
            fastest = std::max(fastest, (v.col(j) - mean).squaredNorm());
        fastest = std::sqrt(fastest);
    }
    const double reach = t + std::max(t, 4 * dt * fastest);
    const Eigen::Vector2d centre = centre_of_gravity(x);
    checked_.reset();
    if (reference_.cols() == x.cols()) {
        double largest = 0;
        for (Eigen::Index j = 0; j < x.cols(); ++j)
            largest = std::max(largest, (x.col(j) - centre - reference_.col(j)).squaredNorm());
        const double bound = 2 * std::sqrt(largest);
        if (reference_distance_ - bound >= reach &&
            bound <= kClearanceResolution * (reference_distance_ - t)) {
            pairs_.clear();  // nothing within reach
            return;
        }
    }
    reference_ = x.colwise() - centre;
    reference_distance_ = min_self_distance(x, self_neighbour_arc(t));
    checked_ = reference_distance_;
    if (reference_distance_ < reach) pairs_ = near_self_pairs(x, t, reach);
    else pairs_.clear();
}

}  // namespace ringjump
