#pragma once
// Camera models for the AHAT depth camera (and, later, the RGB camera).
//
// Pixel convention (OpenCV's): u is the column, v the row, pixel centres at integer
// coordinates, index v*width + u. Camera frame: +z forward along the optical axis, +x towards
// increasing u, +y towards increasing v (down in the image). AHAT depth is the distance in mm
// along the pixel's unit ray, so a pixel's point is ray(u, v) * depth_mm.
#include <Eigen/Core>
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "easyreg/core/types.hpp"

namespace easyreg {

/// Widest or tallest camera image accepted (the HoloLens 2's largest, the PV camera, is 3904
/// wide). Pinhole and fisheye models tabulate a ray per pixel, so a size read from a file or a
/// peer is bounded before that table is sized from it.
inline constexpr int kMaxCameraSide = 4096;

using Pixel = Eigen::Vector2d;

class CameraModel {
public:
    virtual ~CameraModel() = default;

    [[nodiscard]] virtual int width() const = 0;
    [[nodiscard]] virtual int height() const = 0;
    /// Unit ray through a (sub-)pixel position, or nullopt outside the mapped image region.
    [[nodiscard]] virtual std::optional<Vec3> ray(double u, double v) const = 0;
    /// Pixel position a camera-frame point (mm) images to, or nullopt when it does not.
    [[nodiscard]] virtual std::optional<Pixel> project(const Vec3& p_camera) const = 0;
    /// One unit ray per integer pixel (row-major), (0,0,0) where the pixel has no ray.
    /// Computed once at construction so per-frame un-projection is a multiply.
    [[nodiscard]] const std::vector<Eigen::Vector3f>& pixel_rays() const { return pixel_rays_; }
    /// Short name used in files and messages ("unit_ray_table", "pinhole").
    [[nodiscard]] virtual std::string kind() const = 0;

    /// Point (mm, camera frame) at `depth_mm` along the ray through (u, v).
    [[nodiscard]] std::optional<Vec3> unproject(double u, double v, double depth_mm) const {
        auto r = ray(u, v);
        if (!r) return std::nullopt;
        return Vec3(*r * depth_mm);
    }
    [[nodiscard]] bool pixel_has_ray(int u, int v) const {
        return pixel_rays_[static_cast<std::size_t>(v) * width() + u].z() > 0.0f;
    }

protected:
    /// For models defined by formulas: every pixel centre's ray, (0, 0, 0) where it has none.
    /// Call at the end of the derived constructor, once ray() works.
    void fill_pixel_rays();

    std::vector<Eigen::Vector3f> pixel_rays_;
};

/// The per-pixel unit-ray table Research Mode gives for AHAT
/// (`MapImagePointToCameraUnitPlane`, normalised). Between pixel centres the ray is the
/// bilinear blend of the four neighbours, renormalised; `project` inverts that map by Newton's
/// method, so project(unproject(u, v, d)) returns (u, v) to well under 0.01 px.
class UnitRayTableCamera final : public CameraModel {
public:
    /// `rays` row-major, width*height entries; entries with z <= 0 mean "no ray here".
    /// Throws std::invalid_argument when the size is wrong or no pixel has a ray.
    UnitRayTableCamera(int width, int height, std::vector<Eigen::Vector3f> rays);

    [[nodiscard]] int width() const override { return width_; }
    [[nodiscard]] int height() const override { return height_; }
    [[nodiscard]] std::optional<Vec3> ray(double u, double v) const override;
    [[nodiscard]] std::optional<Pixel> project(const Vec3& p_camera) const override;
    [[nodiscard]] std::string kind() const override { return "unit_ray_table"; }

private:
    // Unit-plane coordinates (x/z, y/z) of the interpolated ray, and their pixel Jacobian.
    bool plane_coords(double u, double v, Eigen::Vector2d& xy, Eigen::Matrix2d* J) const;
    std::optional<Pixel> initial_guess(const Eigen::Vector2d& xy) const;
    Pixel nearest_pixel(const Eigen::Vector2d& xy, Pixel start) const;
    std::optional<Pixel> newton(const Eigen::Vector2d& xy, Pixel start) const;

    int width_;
    int height_;
    // Coarse inverse map: unit-plane grid cell -> a pixel that maps into it (Newton's start).
    int inverse_grid_size_ = 128;
    double inverse_grid_extent_ = 0.0;  // half-width of the unit-plane region covered
    std::vector<Eigen::Vector2f> inverse_grid_;
};

/// OpenCV pinhole model with radial-tangential distortion (k1 k2 p1 p2 k3), pixels.
struct PinholeIntrinsics {
    int width = 0;
    int height = 0;
    double fx = 0, fy = 0, cx = 0, cy = 0;
    std::array<double, 5> distortion{};  ///< k1, k2, p1, p2, k3
};

class PinholeCamera final : public CameraModel {
public:
    explicit PinholeCamera(const PinholeIntrinsics& intrinsics);

    [[nodiscard]] int width() const override { return k_.width; }
    [[nodiscard]] int height() const override { return k_.height; }
    [[nodiscard]] std::optional<Vec3> ray(double u, double v) const override;
    [[nodiscard]] std::optional<Pixel> project(const Vec3& p_camera) const override;
    [[nodiscard]] std::string kind() const override { return "pinhole"; }
    [[nodiscard]] const PinholeIntrinsics& intrinsics() const { return k_; }

private:
    Eigen::Vector2d distort(const Eigen::Vector2d& xy, Eigen::Matrix2d* J) const;

    PinholeIntrinsics k_;
    // Largest undistorted radius before the polynomial folds back (wide-angle lenses).
    double max_radius_ = 0.0;
};

/// OpenCV's fisheye (equidistant) model, pixels: a ray at angle θ from the axis lands at
/// radius θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸) on the normalised image plane. Wide
/// lenses like AHAT's (about 120°) follow it where the pinhole polynomial cannot.
struct FisheyeIntrinsics {
    int width = 0;
    int height = 0;
    double fx = 0, fy = 0, cx = 0, cy = 0;
    std::array<double, 4> k{};  ///< k1..k4
};

class FisheyeCamera final : public CameraModel {
public:
    explicit FisheyeCamera(const FisheyeIntrinsics& intrinsics);

    [[nodiscard]] int width() const override { return k_.width; }
    [[nodiscard]] int height() const override { return k_.height; }
    [[nodiscard]] std::optional<Vec3> ray(double u, double v) const override;
    [[nodiscard]] std::optional<Pixel> project(const Vec3& p_camera) const override;
    [[nodiscard]] std::string kind() const override { return "fisheye"; }
    [[nodiscard]] const FisheyeIntrinsics& intrinsics() const { return k_; }

private:
    [[nodiscard]] double distort(double theta, double* derivative) const;

    FisheyeIntrinsics k_;
    double max_theta_ = 0.0;  // largest angle before θ_d(θ) stops increasing
};

}  // namespace easyreg
