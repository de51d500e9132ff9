#include "easyreg/core/camera_model.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace easyreg {
namespace {

// Bilinear cell of a continuous pixel position: top-left corner and fractions in [0, 1].
// The last row/column belongs to the cell before it, so (width-1, height-1) is reachable.
bool cell_of(double u, double v, int w, int h, int& u0, int& v0, double& fu, double& fv) {
    if (!(u >= 0.0 && v >= 0.0 && u <= w - 1 && v <= h - 1)) return false;
    u0 = std::min(static_cast<int>(std::floor(u)), w - 2);
    v0 = std::min(static_cast<int>(std::floor(v)), h - 2);
    fu = u - u0;
    fv = v - v0;
    return true;
}

}  // namespace

UnitRayTableCamera::UnitRayTableCamera(int width, int height, std::vector<Eigen::Vector3f> rays)
    : width_(width), height_(height) {
    if (width < 2 || height < 2) throw std::invalid_argument("unit-ray table must be at least 2x2");
    if (width > kMaxCameraSide || height > kMaxCameraSide)
        throw std::invalid_argument("unit-ray table of " + std::to_string(width) + "x" + std::to_string(height) +
                                    " is larger than " + std::to_string(kMaxCameraSide) + " on a side");
    if (rays.size() != static_cast<std::size_t>(width) * height)
        throw std::invalid_argument("unit-ray table has " + std::to_string(rays.size()) +
                                    " entries, expected " + std::to_string(width * height));
    std::size_t mapped = 0;
    for (auto& r : rays) {
        if (!(r.z() > 0.0f) || !r.allFinite()) {
            r.setZero();
            continue;
        }
        // Normalise only what is not unit already, so a table that went through a file
        // (serialised after normalising) comes back bit for bit.
        if (std::abs(r.squaredNorm() - 1.0f) > 1e-6f) r.normalize();
        // A ray within 0.06 deg of the image plane (or one whose norm overflowed) is a hole:
        // its x/z would be unbounded, and the inverse grid below is sized from x/z.
        if (!r.allFinite() || !(r.z() > 1e-3f)) {
            r.setZero();
            continue;
        }
        ++mapped;
    }
    if (mapped == 0) throw std::invalid_argument("unit-ray table maps no pixel (every z <= 0)");
    pixel_rays_ = std::move(rays);

    // Coarse inverse map for Newton's starting point: splat every mapped pixel into a grid over
    // the unit plane, then fill empty cells from their neighbours.
    for (const auto& r : pixel_rays_)
        if (r.z() > 0.0f)
            inverse_grid_extent_ = std::max<double>(
                inverse_grid_extent_, std::max(std::abs(r.x() / r.z()), std::abs(r.y() / r.z())));
    inverse_grid_extent_ = inverse_grid_extent_ > 0.0 ? inverse_grid_extent_ * 1.001 : 1.0;  // one central ray: any extent
    const int n = inverse_grid_size_;
    inverse_grid_.assign(static_cast<std::size_t>(n) * n, Eigen::Vector2f(-1.0f, -1.0f));
    auto cell = [&](double x) {
        return std::clamp(static_cast<int>((x / inverse_grid_extent_ + 1.0) * 0.5 * n), 0, n - 1);
    };
    for (int v = 0; v < height_; ++v)
        for (int u = 0; u < width_; ++u) {
            const auto& r = pixel_rays_[static_cast<std::size_t>(v) * width_ + u];
            if (r.z() > 0.0f)
                inverse_grid_[cell(r.y() / r.z()) * n + cell(r.x() / r.z())] =
                    Eigen::Vector2f(u, v);
        }
    for (bool changed = true; changed;) {
        changed = false;
        auto next = inverse_grid_;
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                if (next[j * n + i].x() >= 0.0f) continue;
                for (auto [di, dj] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
                    int a = i + di, b = j + dj;
                    if (a < 0 || b < 0 || a >= n || b >= n) continue;
                    if (inverse_grid_[b * n + a].x() >= 0.0f) {
                        next[j * n + i] = inverse_grid_[b * n + a];
                        changed = true;
                        break;
                    }
                }
            }
        inverse_grid_ = std::move(next);
    }
}

bool UnitRayTableCamera::plane_coords(double u, double v, Eigen::Vector2d& xy,
                                      Eigen::Matrix2d* J) const {
    int u0, v0;
    double fu, fv;
    if (!cell_of(u, v, width_, height_, u0, v0, fu, fv)) return false;
    auto at = [&](int du, int dv) -> Eigen::Vector3d {
        return pixel_rays_[static_cast<std::size_t>(v0 + dv) * width_ + u0 + du].cast<double>();
    };
    const Eigen::Vector3d r00 = at(0, 0), r10 = at(1, 0), r01 = at(0, 1), r11 = at(1, 1);
    if (r00.z() <= 0 || r10.z() <= 0 || r01.z() <= 0 || r11.z() <= 0) return false;
    const Eigen::Vector3d r = (1 - fu) * (1 - fv) * r00 + fu * (1 - fv) * r10 +
                              (1 - fu) * fv * r01 + fu * fv * r11;
    xy = Eigen::Vector2d(r.x() / r.z(), r.y() / r.z());
    if (J) {
        const Eigen::Vector3d dr_du = (1 - fv) * (r10 - r00) + fv * (r11 - r01);
        const Eigen::Vector3d dr_dv = (1 - fu) * (r01 - r00) + fu * (r11 - r10);
        const double z2 = r.z() * r.z();
        for (int c = 0; c < 2; ++c) {
            const Eigen::Vector3d& d = c == 0 ? dr_du : dr_dv;
            (*J)(0, c) = (d.x() * r.z() - r.x() * d.z()) / z2;
            (*J)(1, c) = (d.y() * r.z() - r.y() * d.z()) / z2;
        }
    }
    return true;
}

std::optional<Vec3> UnitRayTableCamera::ray(double u, double v) const {
    Eigen::Vector2d xy;
    if (!plane_coords(u, v, xy, nullptr)) return std::nullopt;
    return Vec3(xy.x(), xy.y(), 1.0).normalized();
}

std::optional<Pixel> UnitRayTableCamera::initial_guess(const Eigen::Vector2d& xy) const {
    const int n = inverse_grid_size_;
    const int i = static_cast<int>((xy.x() / inverse_grid_extent_ + 1.0) * 0.5 * n);
    const int j = static_cast<int>((xy.y() / inverse_grid_extent_ + 1.0) * 0.5 * n);
    if (i < 0 || j < 0 || i >= n || j >= n) return std::nullopt;
    const auto& g = inverse_grid_[j * n + i];
    if (g.x() < 0.0f) return std::nullopt;
    return Pixel(g.x(), g.y());
}

Pixel UnitRayTableCamera::nearest_pixel(const Eigen::Vector2d& target, Pixel start) const {
    // Discrete descent over mapped pixels: the map is smooth and monotone, so walking to the
    // neighbour whose ray is closest ends at the pixel nearest the target, from anywhere.
    auto dist = [&](int u, int v) {
        if (u < 0 || v < 0 || u >= width_ || v >= height_) return std::numeric_limits<double>::infinity();
        const auto& r = pixel_rays_[static_cast<std::size_t>(v) * width_ + u];
        if (!(r.z() > 0.0f)) return std::numeric_limits<double>::infinity();
        return (Eigen::Vector2d(r.x() / r.z(), r.y() / r.z()) - target).squaredNorm();
    };
    int u = static_cast<int>(std::lround(start.x())), v = static_cast<int>(std::lround(start.y()));
    double best = dist(u, v);
    for (int steps = 0; steps < width_ + height_; ++steps) {
        int bu = u, bv = v;
        for (int dv = -1; dv <= 1; ++dv)
            for (int du = -1; du <= 1; ++du) {
                const double d = dist(u + du, v + dv);
                if (d < best) {
                    best = d;
                    bu = u + du;
                    bv = v + dv;
                }
            }
        if (bu == u && bv == v) break;
        u = bu;
        v = bv;
    }
    return Pixel(u, v);
}

std::optional<Pixel> UnitRayTableCamera::project(const Vec3& p_camera) const {
    if (!(p_camera.z() > 0.0)) return std::nullopt;
    const Eigen::Vector2d target(p_camera.x() / p_camera.z(), p_camera.y() / p_camera.z());
    auto start = initial_guess(target);
    if (!start) return std::nullopt;
    const Pixel near = nearest_pixel(target, *start);
    // Newton from the nearest pixel and, at the rim of the image circle where some of its cells
    // are unmapped, from the centres of the four cells around it.
    for (const Pixel& from : {near, Pixel(near + Pixel(0.5, 0.5)), Pixel(near + Pixel(-0.5, 0.5)),
                              Pixel(near + Pixel(0.5, -0.5)), Pixel(near + Pixel(-0.5, -0.5))}) {
        if (auto uv = newton(target, from)) return uv;
    }
    return std::nullopt;
}

std::optional<Pixel> UnitRayTableCamera::newton(const Eigen::Vector2d& target, Pixel uv) const {
    Eigen::Vector2d xy;
    Eigen::Matrix2d J;
    if (!plane_coords(uv.x(), uv.y(), xy, &J)) return std::nullopt;
    for (int it = 0; it < 30; ++it) {
        const Eigen::Vector2d err = target - xy;
        if (err.norm() < 1e-10) return uv;
        Eigen::Vector2d step = J.inverse() * err;
        // Damped: a step that leaves the mapped region or does not improve is halved.
        bool moved = false;
        for (int halve = 0; halve < 12 && !moved; ++halve, step *= 0.5) {
            const Pixel cand = uv + step;
            Eigen::Vector2d xy_c;
            Eigen::Matrix2d J_c;
            if (plane_coords(cand.x(), cand.y(), xy_c, &J_c) &&
                (target - xy_c).norm() < err.norm()) {
                uv = cand;
                xy = xy_c;
                J = J_c;
                moved = true;
            }
        }
        if (!moved) break;
    }
    // Accept only a converged solution: 1e-7 on the unit plane is ~3e-5 px at AHAT's focal length.
    if ((target - xy).norm() < 1e-7) return uv;
    return std::nullopt;
}

void CameraModel::fill_pixel_rays() {
    pixel_rays_.assign(static_cast<std::size_t>(width()) * height(), Eigen::Vector3f::Zero());
    for (int v = 0; v < height(); ++v)
        for (int u = 0; u < width(); ++u)
            if (auto r = ray(u, v)) pixel_rays_[static_cast<std::size_t>(v) * width() + u] = r->cast<float>();
}

PinholeCamera::PinholeCamera(const PinholeIntrinsics& k) : k_(k) {
    if (k.width <= 0 || k.height <= 0 || !(k.fx > 0) || !(k.fy > 0))
        throw std::invalid_argument("pinhole camera needs positive width, height, fx and fy");
    if (k.width > kMaxCameraSide || k.height > kMaxCameraSide)
        throw std::invalid_argument("pinhole camera of " + std::to_string(k.width) + "x" + std::to_string(k.height) +
                                    " is larger than " + std::to_string(kMaxCameraSide) + " on a side");
    const auto& d = k_.distortion;
    max_radius_ = 5.0;
    for (double r = 0.0; r < 5.0; r += 1e-3) {
        const double r2 = r * r;
        if (1 + 3 * d[0] * r2 + 5 * d[1] * r2 * r2 + 7 * d[4] * r2 * r2 * r2 <= 0.0) {
            max_radius_ = r;
            break;
        }
    }
    fill_pixel_rays();
}

Eigen::Vector2d PinholeCamera::distort(const Eigen::Vector2d& p, Eigen::Matrix2d* J) const {
    const auto& d = k_.distortion;
    const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d[4];
    const double x = p.x(), y = p.y(), r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const Eigen::Vector2d out(x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                              y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y);
    if (J) {
        const double dradial_dr2 = k1 + r2 * (2 * k2 + 3 * k3 * r2);
        (*J)(0, 0) = radial + 2 * x * x * dradial_dr2 + 2 * p1 * y + 6 * p2 * x;
        (*J)(0, 1) = 2 * x * y * dradial_dr2 + 2 * p1 * x + 2 * p2 * y;
        (*J)(1, 0) = 2 * x * y * dradial_dr2 + 2 * p1 * x + 2 * p2 * y;
        (*J)(1, 1) = radial + 2 * y * y * dradial_dr2 + 6 * p1 * y + 2 * p2 * x;
    }
    return out;
}

std::optional<Pixel> PinholeCamera::project(const Vec3& p) const {
    if (!(p.z() > 0.0)) return std::nullopt;
    const Eigen::Vector2d xy(p.x() / p.z(), p.y() / p.z());
    if (xy.norm() > max_radius_) return std::nullopt;
    const Eigen::Vector2d d = distort(xy, nullptr);
    const Pixel uv(k_.fx * d.x() + k_.cx, k_.fy * d.y() + k_.cy);
    if (uv.x() < -0.5 || uv.y() < -0.5 || uv.x() > k_.width - 0.5 || uv.y() > k_.height - 0.5)
        return std::nullopt;
    return uv;
}

std::optional<Vec3> PinholeCamera::ray(double u, double v) const {
    if (u < -0.5 || v < -0.5 || u > k_.width - 0.5 || v > k_.height - 0.5) return std::nullopt;
    const Eigen::Vector2d target((u - k_.cx) / k_.fx, (v - k_.cy) / k_.fy);
    Eigen::Vector2d xy = target;  // Newton on distort(xy) = target, from the distorted point
    Eigen::Matrix2d J;
    for (int it = 0; it < 50; ++it) {
        const Eigen::Vector2d err = target - distort(xy, &J);
        if (err.norm() < 1e-12) break;
        xy += J.inverse() * err;
        if (!xy.allFinite()) return std::nullopt;
    }
    if ((target - distort(xy, nullptr)).norm() > 1e-9 || xy.norm() > max_radius_)
        return std::nullopt;
    return Vec3(xy.x(), xy.y(), 1.0).normalized();
}

FisheyeCamera::FisheyeCamera(const FisheyeIntrinsics& k) : k_(k) {
    if (k.width <= 0 || k.height <= 0 || !(k.fx > 0) || !(k.fy > 0))
        throw std::invalid_argument("fisheye camera needs positive width, height, fx and fy");
    if (k.width > kMaxCameraSide || k.height > kMaxCameraSide)
        throw std::invalid_argument("fisheye camera of " + std::to_string(k.width) + "x" + std::to_string(k.height) +
                                    " is larger than " + std::to_string(kMaxCameraSide) + " on a side");
    max_theta_ = 0.999 * M_PI;
    for (double t = 1e-3; t < 0.999 * M_PI; t += 1e-3) {
        double d = 0.0;
        (void)distort(t, &d);
        if (d <= 0.0) {
            max_theta_ = t;
            break;
        }
    }
    fill_pixel_rays();
}

double FisheyeCamera::distort(double t, double* derivative) const {
    const auto& c = k_.k;
    const double t2 = t * t;
    if (derivative) *derivative = 1 + t2 * (3 * c[0] + t2 * (5 * c[1] + t2 * (7 * c[2] + t2 * 9 * c[3])));
    return t * (1 + t2 * (c[0] + t2 * (c[1] + t2 * (c[2] + t2 * c[3]))));
}

std::optional<Pixel> FisheyeCamera::project(const Vec3& p) const {
    const double r = std::hypot(p.x(), p.y());
    const double theta = std::atan2(r, p.z());
    if (theta > max_theta_ || p.norm() == 0.0) return std::nullopt;
    const double td = distort(theta, nullptr);
    const double s = r > 1e-12 ? td / r : 1.0 / p.z();
    const Pixel uv(k_.fx * s * p.x() + k_.cx, k_.fy * s * p.y() + k_.cy);
    if (uv.x() < -0.5 || uv.y() < -0.5 || uv.x() > k_.width - 0.5 || uv.y() > k_.height - 0.5) return std::nullopt;
    return uv;
}

std::optional<Vec3> FisheyeCamera::ray(double u, double v) const {
    if (u < -0.5 || v < -0.5 || u > k_.width - 0.5 || v > k_.height - 0.5) return std::nullopt;
    const double x = (u - k_.cx) / k_.fx, y = (v - k_.cy) / k_.fy;
    const double td = std::hypot(x, y);
    if (td < 1e-12) return Vec3(0, 0, 1);
    double t = std::min(td, max_theta_);  // Newton on distort(θ) = θ_d
    for (int it = 0; it < 50; ++it) {
        double d = 0.0;
        const double err = distort(t, &d) - td;
        if (std::abs(err) < 1e-13) break;
        if (!(d > 0)) return std::nullopt;
        t = std::clamp(t - err / d, 0.0, max_theta_);
    }
    if (std::abs(distort(t, nullptr) - td) > 1e-9 || t >= max_theta_) return std::nullopt;
    const double s = std::sin(t) / td;
    return Vec3(s * x, s * y, std::cos(t));
}

}  // namespace easyreg
