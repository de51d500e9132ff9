#include "easyreg/sim/simulator.hpp"
#include "easyreg/core/ticks.hpp"

#include <cmath>

#include "random.hpp"

namespace easyreg::sim {
namespace {

enum Stream : std::uint64_t { kFlyDecide = 0, kFlyCover = 1, kDepthNoise = 2, kAbNoise = 4 };

// Smallest positive distance to an axis-aligned ellipsoid, or -1.
double ellipsoid_hit(const Vec3& o, const Vec3& d, const Vec3& c, const Vec3& radii, Vec3& n) {
    const Vec3 os = (o - c).cwiseQuotient(radii), ds = d.cwiseQuotient(radii);
    const double a = ds.squaredNorm(), b = os.dot(ds), cc = os.squaredNorm() - 1.0;
    const double disc = b * b - a * cc;
    if (disc < 0) return -1.0;
    const double sq = std::sqrt(disc);
    double t = (-b - sq) / a;
    if (t <= 1e-6) t = (-b + sq) / a;
    if (t <= 1e-6) return -1.0;
    const Vec3 p = o + t * d;
    n = (p - c).cwiseQuotient(radii.cwiseProduct(radii)).normalized();
    return t;
}

}  // namespace

Simulator::Simulator(const TriangleMesh& mesh, const CameraModel& camera, Scenario scenario)
    : mesh_(mesh), raycaster_(mesh_), camera_(camera), scenario_(std::move(scenario)) {
    materials_.push_back(material_by_name(scenario_.anatomy_material));
    materials_.push_back(material_by_name(scenario_.table.material));
    for (const auto& o : scenario_.occluders) materials_.push_back(material_by_name(o.material));
    for (const auto& b : scenario_.boards) {  // three materials per board: light, dark, tape
        materials_.push_back({"board_light", b.albedo_light, b.depth_bias_mm});
        materials_.push_back({"board_dark", b.albedo_dark, b.depth_bias_mm});
        materials_.push_back(material_by_name("retroreflective"));
    }
}

Simulator::Hit Simulator::cast(const Vec3& ray_c, const Pose& T_model_camera,
                               const Pose& T_world_camera, double t_s) const {
    Hit best;
    double best_t = std::numeric_limits<double>::infinity();
    const Vec3 d_m = T_model_camera.linear() * ray_c;
    if (auto h = raycaster_.intersect(T_model_camera.translation(), d_m)) {
        best_t = h->t;
        best.cos_incidence = std::abs(h->normal_unit.dot(d_m));
        best.material = 0;
        best.backface = h->normal_unit.dot(d_m) > 0;
    }
    const Vec3 o_w = T_world_camera.translation();
    const Vec3 d_w = T_world_camera.linear() * ray_c;
    const auto& table = scenario_.table;
    if (table.enabled && std::abs(d_w.z()) > 1e-12) {
        const double t = (table.height_mm - o_w.z()) / d_w.z();
        const Vec3 p = o_w + t * d_w;
        const Vec3& c = scenario_.anatomy_pivot_world;
        if (t > 0 && t < best_t && std::abs(p.x() - c.x()) <= 0.5 * table.size_x_mm &&
            std::abs(p.y() - c.y()) <= 0.5 * table.size_y_mm) {
            best_t = t;
            best.cos_incidence = std::abs(d_w.z());
            best.material = 1;
        }
    }
    for (std::size_t k = 0; k < scenario_.occluders.size(); ++k) {
        const auto& o = scenario_.occluders[k];
        if (t_s < o.appear_s || t_s >= o.disappear_s) continue;
        Vec3 n;
        const double t = ellipsoid_hit(o_w, d_w, o.center_mm + o.velocity_mm_s * t_s, o.radii_mm, n);
        if (t > 0 && t < best_t) {
            best_t = t;
            best.cos_incidence = std::abs(n.dot(d_w));
            best.material = static_cast<int>(2 + k);
        }
    }
    const int first_board = static_cast<int>(2 + scenario_.occluders.size());
    for (std::size_t k = 0; k < scenario_.boards.size(); ++k) {
        const Board& b = scenario_.boards[k];
        const Pose T_board_world = b.T_world_board.inverse();
        const Vec3 o_b = T_board_world * o_w, d_b = T_board_world.linear() * d_w;
        if (std::abs(d_b.z()) < 1e-12) continue;
        const double t = -o_b.z() / d_b.z();
        if (!(t > 0 && t < best_t)) continue;
        const Vec3 p = o_b + t * d_b;
        const double hx = 0.5 * b.squares_x * b.square_mm, hy = 0.5 * b.squares_y * b.square_mm;
        if (std::abs(p.x()) > hx + b.square_mm || std::abs(p.y()) > hy + b.square_mm) continue;
        bool dark = false, tape = false;
        if (b.checker && std::abs(p.x()) < hx && std::abs(p.y()) < hy) {
            const auto i = static_cast<int>(std::floor((p.x() + hx) / b.square_mm));
            const auto j = static_cast<int>(std::floor((p.y() + hy) / b.square_mm));
            dark = (i + j) % 2 == 0;
        }
        for (const auto& tp : b.tape)
            tape = tape || (std::abs(p.x() - tp.x_mm) <= 0.5 * tp.side_mm && std::abs(p.y() - tp.y_mm) <= 0.5 * tp.side_mm);
        best_t = t;
        best.cos_incidence = std::abs(d_b.z());
        best.material = first_board + 3 * static_cast<int>(k) + (tape ? 2 : dark ? 1 : 0);
        best.extra_bias_mm = tape ? 0.0 : b.bias_slope * p.x();
        best.backface = false;
    }
    if (best.material >= 0) best.range_mm = best_t;
    return best;
}

SimulatedFrame Simulator::render(int index) const {
    const auto& sc = scenario_;
    const auto& sp = sc.sensor;
    const double t_s = sc.time_s(index);
    SimulatedFrame out;
    out.T_world_model = sc.T_world_model(t_s);
    const Pose T_world_rig = sc.T_world_rig(t_s);
    const Pose T_world_camera = T_world_rig * sc.T_rig_camera;
    out.T_camera_model = T_world_camera.inverse() * out.T_world_model;
    const Pose T_model_camera = out.T_world_model.inverse() * T_world_camera;

    const int W = camera_.width(), H = camera_.height();
    const std::size_t N = static_cast<std::size_t>(W) * H;
    const auto& rays = camera_.pixel_rays();
    std::vector<double> range(N, 0.0), ab(N, 0.0);
    std::vector<int> material(N, -1);
    std::vector<char> backface(N, 0);
    std::vector<double> extra_bias(N, 0.0);

#pragma omp parallel for schedule(dynamic, 4)
    for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u) {
            const std::size_t i = static_cast<std::size_t>(v) * W + u;
            if (!(rays[i].z() > 0.0f)) continue;
            const Vec3 ray = rays[i].cast<double>();
            const Hit h = cast(ray, T_model_camera, T_world_camera, t_s);
            if (h.material < 0) continue;
            range[i] = h.range_mm;
            material[i] = h.material;
            backface[i] = h.backface;
            extra_bias[i] = h.extra_bias_mm;
            ab[i] = ideal_brightness(sp, materials_[h.material].albedo, h.cos_incidence, ray.z(),
                                     h.range_mm);
        }

    // Mixed ("flying") pixels: a pixel whose footprint straddles a depth edge returns the
    // brightness-weighted blend of the two surfaces' phases, i.e. a depth between them.
    std::vector<double> mixed_range = range, mixed_ab = ab;
    if (sp.flying_pixels) {
#pragma omp parallel for schedule(static)
        for (int v = 1; v < H - 1; ++v)
            for (int u = 1; u < W - 1; ++u) {
                const std::size_t i = static_cast<std::size_t>(v) * W + u;
                if (material[i] < 0) continue;
                // The neighbour across the largest depth step, on either side of the edge.
                std::size_t other = i;
                double jump = 0.0;
                for (std::size_t j : {i - 1, i + 1, i - W, i + W})
                    if (material[j] >= 0 && std::abs(range[j] - range[i]) > jump) {
                        jump = std::abs(range[j] - range[i]);
                        other = j;
                    }
                if (jump < sp.flying_edge_mm ||
                    uniform01(sc.seed, index, i, kFlyDecide) >= sp.flying_probability)
                    continue;
                const double cover = uniform01(sc.seed, index, i, kFlyCover);
                const double wa = cover * ab[i], wb = (1.0 - cover) * ab[other];
                if (wa + wb <= 0) continue;
                mixed_range[i] = (wa * range[i] + wb * range[other]) / (wa + wb);
                mixed_ab[i] = wa + wb;
            }
    }

    for (std::size_t i = 0; i < N; ++i)
        if (material[i] == 0) {
            ++out.anatomy_pixels;
            out.anatomy_backface_pixels += backface[i];
        }

    Frame& f = out.frame;
    f = Frame::blank(W, H, depth_code::kOutsideIllumination);
    f.sequence = static_cast<std::uint64_t>(index);
    f.host_ticks = sc.start_ticks + seconds_to_ticks(t_s);
    f.T_world_rig = T_world_rig;
#pragma omp parallel for schedule(static)
    for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u) {
            const std::size_t i = static_cast<std::size_t>(v) * W + u;
            if (!(rays[i].z() > 0.0f)) continue;  // outside the illuminated circle: 4095
            if (material[i] < 0) {                 // nothing within reach reflects: too dark
                f.depth_mm[i] = depth_code::kLowSignal;
                continue;
            }
            double b = mixed_ab[i];
            if (sp.brightness_noise) b += std::sqrt(b) * normal01(sc.seed, index, i, kAbNoise);
            b = std::clamp(b, 0.0, sp.ab_saturation);
            f.active_brightness[i] = static_cast<std::uint16_t>(std::lround(b));
            if (sp.low_signal && b < sp.low_signal_ab) {
                f.depth_mm[i] = depth_code::kLowSignal;
                continue;
            }
            double r = mixed_range[i];
            if (sp.material_bias) r += materials_[material[i]].depth_bias_mm + extra_bias[i];
            if (sp.phase_wrap) r = std::fmod(r, sp.wrap_range_mm);
            if (sp.depth_noise)
                r += depth_sigma_mm(sp, mixed_ab[i]) * normal01(sc.seed, index, i, kDepthNoise);
            f.depth_mm[i] = static_cast<std::uint16_t>(
                std::clamp<long>(std::lround(r), 1, depth_code::kInvalidMin - 1));
        }
    return out;
}

}  // namespace easyreg::sim
