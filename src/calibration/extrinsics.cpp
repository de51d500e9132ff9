#include "easyreg/calibration/extrinsics.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <stdexcept>

#include "easyreg/core/rigid_fit.hpp"

namespace easyreg {
namespace {

cv::Mat camera_matrix(const PinholeIntrinsics& c) {
    return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}
cv::Mat distortion(const PinholeIntrinsics& c) {
    cv::Mat d(5, 1, CV_64F);
    for (int k = 0; k < 5; ++k) d.at<double>(k) = c.distortion[k];
    return d;
}

/// The board's pose in a camera from its corners (solvePnP, iterative).
Pose board_pose(const PinholeIntrinsics& cam, const std::vector<Vec3>& obj, const std::vector<Eigen::Vector2d>& px) {
    std::vector<cv::Point3d> o;
    std::vector<cv::Point2d> p;
    for (const auto& x : obj) o.emplace_back(x.x(), x.y(), x.z());
    for (const auto& x : px) p.emplace_back(x.x(), x.y());
    cv::Mat rvec, tvec;
    cv::solvePnP(o, p, camera_matrix(cam), distortion(cam), rvec, tvec);
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    Pose T = Pose::Identity();
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) T.linear()(i, j) = R.at<double>(i, j);
        T.translation()(i) = tvec.at<double>(i);
    }
    return T;
}

/// OpenCV's pinhole projection with k1 k2 p1 p2 k3, for Ceres' automatic derivatives.
template <typename T>
void project(const PinholeIntrinsics& c, const T* p, T* uv) {
    const T x = p[0] / p[2], y = p[1] / p[2];
    const T r2 = x * x + y * y;
    const T radial = T(1) + T(c.distortion[0]) * r2 + T(c.distortion[1]) * r2 * r2 + T(c.distortion[4]) * r2 * r2 * r2;
    const T p1 = T(c.distortion[2]), p2 = T(c.distortion[3]);
    const T xd = x * radial + T(2) * p1 * x * y + p2 * (r2 + T(2) * x * x);
    const T yd = y * radial + p1 * (r2 + T(2) * y * y) + T(2) * p2 * x * y;
    uv[0] = T(c.fx) * xd + T(c.cx);
    uv[1] = T(c.fy) * yd + T(c.cy);
}

// Residual of one corner in the RGB image (board pose only) or in the AHAT image (board pose
// followed by T_ahat_rgb).
struct CornerResidual {
    PinholeIntrinsics cam;
    Vec3 X;
    Eigen::Vector2d observed;
    bool through_extrinsics;
    template <typename T>
    bool operator()(const T* board, const T* extr, T* res) const {
        const T Xb[3] = {T(X.x()), T(X.y()), T(X.z())};
        T p[3], q[3];
        ceres::AngleAxisRotatePoint(board, Xb, p);
        for (int i = 0; i < 3; ++i) p[i] += board[3 + i];
        if (through_extrinsics) {
            ceres::AngleAxisRotatePoint(extr, p, q);
            for (int i = 0; i < 3; ++i) p[i] = q[i] + extr[3 + i];
        }
        T uv[2];
        project(cam, p, uv);
        res[0] = uv[0] - T(observed.x());
        res[1] = uv[1] - T(observed.y());
        return true;
    }
};

void to_params(const Pose& T, double* out) {
    const Eigen::AngleAxisd aa(T.linear());
    const Vec3 w = aa.angle() * aa.axis();
    for (int i = 0; i < 3; ++i) out[i] = w(i), out[3 + i] = T.translation()(i);
}
Pose from_params(const double* in) {
    const Vec3 w(in[0], in[1], in[2]);
    Pose T = Pose::Identity();
    if (w.norm() > 0) T.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    T.translation() = Vec3(in[3], in[4], in[5]);
    return T;
}

double rgb_in_ahat_rmse(const PinholeIntrinsics& ahat, const Pose& T_ahat_rgb, const std::vector<std::vector<Vec3>>& rgb_pts,
                        const std::vector<StereoView>& views) {
    double ss = 0.0;
    std::size_t n = 0;
    for (std::size_t v = 0; v < views.size(); ++v)
        for (std::size_t k = 0; k < rgb_pts[v].size(); ++k) {
            const Vec3 p = T_ahat_rgb * rgb_pts[v][k];
            double uv[2];
            project(ahat, p.data(), uv);
            ss += (Eigen::Vector2d(uv[0], uv[1]) - views[v].ahat_corners[k]).squaredNorm();
            ++n;
        }
    return n ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
}

}  // namespace

ExtrinsicsResult calibrate_extrinsics(const PinholeIntrinsics& rgb, const PinholeIntrinsics& ahat,
                                      const ChessboardSpec& board, const std::vector<StereoView>& views) {
    const std::vector<Vec3> obj = chessboard_points(board);
    if (views.size() < 2) throw std::invalid_argument("extrinsics need at least 2 board views seen by both cameras");
    for (const auto& v : views)
        if (v.rgb_corners.size() != obj.size() || v.ahat_corners.size() != obj.size())
            throw std::invalid_argument("a view's corner count does not match the board");
    // 1. The board corners in each camera's frame, then the rigid transform between the sets.
    std::vector<Pose> T_rgb_board, T_ahat_board;
    std::vector<std::vector<Vec3>> rgb_pts(views.size());
    std::vector<Vec3> all_rgb, all_ahat;
    for (std::size_t v = 0; v < views.size(); ++v) {
        T_rgb_board.push_back(board_pose(rgb, obj, views[v].rgb_corners));
        T_ahat_board.push_back(board_pose(ahat, obj, views[v].ahat_corners));
        for (const auto& X : obj) {
            rgb_pts[v].push_back(T_rgb_board[v] * X);
            all_rgb.push_back(rgb_pts[v].back());
            all_ahat.push_back(T_ahat_board[v] * X);
        }
    }
    ExtrinsicsResult r;
    r.views = static_cast<int>(views.size());
    r.T_ahat_rgb_svd = rigid_fit(all_rgb, all_ahat);
    r.rmse_rgb_in_ahat_px_svd = rgb_in_ahat_rmse(ahat, r.T_ahat_rgb_svd, rgb_pts, views);

    // 2. Joint refinement: every board pose and the extrinsics against both images' corners.
    std::vector<std::array<double, 6>> boards(views.size());
    for (std::size_t v = 0; v < views.size(); ++v) to_params(T_rgb_board[v], boards[v].data());
    double extr[6];
    to_params(r.T_ahat_rgb_svd, extr);
    ceres::Problem problem;
    for (std::size_t v = 0; v < views.size(); ++v)
        for (std::size_t k = 0; k < obj.size(); ++k) {
            for (int cam = 0; cam < 2; ++cam) {
                auto* cost = new ceres::AutoDiffCostFunction<CornerResidual, 2, 6, 6>(new CornerResidual{
                    cam == 0 ? rgb : ahat, obj[k], cam == 0 ? views[v].rgb_corners[k] : views[v].ahat_corners[k], cam == 1});
                problem.AddResidualBlock(cost, nullptr, boards[v].data(), extr);
            }
        }
    ceres::Solver::Options opt;
    opt.linear_solver_type = ceres::DENSE_SCHUR;
    opt.max_num_iterations = 100;
    opt.function_tolerance = 1e-12;
    ceres::Solver::Summary summary;
    ceres::Solve(opt, &problem, &summary);
    if (!summary.IsSolutionUsable())
        throw std::invalid_argument("the joint refinement failed: " + summary.message);
    r.T_ahat_rgb = from_params(extr);
    r.rmse_joint_px = std::sqrt(2.0 * summary.final_cost / static_cast<double>(views.size() * obj.size() * 2));
    // Still the corners as the RGB camera alone places them (its own solvePnP poses), through
    // the refined extrinsics: the paper's measure, comparable with the SVD answer's.
    r.rmse_rgb_in_ahat_px = rgb_in_ahat_rmse(ahat, r.T_ahat_rgb, rgb_pts, views);
    return r;
}

}  // namespace easyreg
