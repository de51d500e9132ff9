#include "easyreg/calibration/intrinsics.hpp"
#include "easyreg/core/stats.hpp"

#include <algorithm>
#include <map>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

namespace easyreg {
namespace {

std::vector<cv::Point3f> board_points(const ChessboardSpec& b) {
    std::vector<cv::Point3f> pts;
    for (const Vec3& p : chessboard_points(b))
        pts.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
    return pts;
}

double reprojection_rmse(const std::vector<cv::Point3f>& obj, const std::vector<cv::Point2f>& img,
                         const cv::Mat& K, const cv::Mat& dist, const cv::Mat& rvec, const cv::Mat& tvec) {
    std::vector<cv::Point2f> proj;
    cv::projectPoints(obj, rvec, tvec, K, dist, proj);
    double ss = 0.0;
    for (std::size_t i = 0; i < img.size(); ++i) {
        const cv::Point2f d = proj[i] - img[i];
        ss += d.x * d.x + d.y * d.y;
    }
    return std::sqrt(ss / static_cast<double>(img.size()));
}

void mean_sd(const std::vector<double>& v, double& mean, double& sd) {
    mean = sd = 0.0;
    if (v.empty()) return;
    mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
    double ss = 0.0;
    for (double x : v) ss += (x - mean) * (x - mean);
    sd = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
}

}  // namespace

std::optional<std::vector<Eigen::Vector2d>> detect_chessboard(const GrayImage& im, const ChessboardSpec& board) {
    if (im.width <= 0 || im.height <= 0 || im.pixels.size() != static_cast<std::size_t>(im.width) * im.height)
        return std::nullopt;
    const cv::Mat m(im.height, im.width, CV_8UC1, const_cast<std::uint8_t*>(im.pixels.data()));
    std::vector<cv::Point2f> c;
    if (!cv::findChessboardCorners(m, cv::Size(board.cols, board.rows), c,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
        return std::nullopt;
    // The refinement window must stay inside one square: a fixed 23-pixel window suits
    // photographs, but the AHAT camera sees a 30 mm square at 450 mm as about 12 pixels, and a
    // window reaching the next corners pulls every corner off by pixels.
    std::vector<double> spacing;
    for (int r = 0; r < board.rows; ++r)
        for (int k = 0; k < board.cols; ++k) {
            const auto& a = c[static_cast<std::size_t>(r * board.cols + k)];
            if (k + 1 < board.cols) {
                const auto& b = c[static_cast<std::size_t>(r * board.cols + k + 1)];
                spacing.push_back(std::hypot(a.x - b.x, a.y - b.y));
            }
            if (r + 1 < board.rows) {
                const auto& b = c[static_cast<std::size_t>((r + 1) * board.cols + k)];
                spacing.push_back(std::hypot(a.x - b.x, a.y - b.y));
            }
        }
    const double median_spacing = median(std::move(spacing));
    // OpenCV's usual 11-pixel half-window where squares are large (photographs), else about
    // half a square.
    const int half = median_spacing >= 26.0 ? 11 : std::clamp(static_cast<int>(median_spacing / 2) - 1, 2, 11);
    cv::cornerSubPix(m, c, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
    std::vector<Eigen::Vector2d> out;
    for (const auto& q : c) out.emplace_back(q.x, q.y);
    return out;
}

std::vector<Vec3> chessboard_points(const ChessboardSpec& b) {
    std::vector<Vec3> pts;
    for (int r = 0; r < b.rows; ++r)
        for (int c = 0; c < b.cols; ++c) pts.emplace_back(c * b.square_mm, r * b.square_mm, 0.0);
    return pts;
}


namespace {

std::vector<cv::Point3d> to_d(const std::vector<cv::Point3f>& v) { return {v.begin(), v.end()}; }
std::vector<cv::Point2d> to_d(const std::vector<cv::Point2f>& v) { return {v.begin(), v.end()}; }

double fisheye_rmse(const std::vector<cv::Point3d>& obj, const std::vector<cv::Point2d>& img, const cv::Vec3d& rvec,
                    const cv::Vec3d& tvec, const cv::Matx33d& K, const cv::Vec4d& D) {
    std::vector<cv::Point2d> proj;
    cv::fisheye::projectPoints(obj, proj, rvec, tvec, K, D);
    double ss = 0.0;
    for (std::size_t i = 0; i < img.size(); ++i) ss += std::pow(cv::norm(proj[i] - img[i]), 2);
    return std::sqrt(ss / static_cast<double>(img.size()));
}

/// OpenCV's fisheye model on the calibration split; held-out boards posed from their corners
/// undistorted to the normalised plane, then reprojected through the model.
void calibrate_fisheye(const std::vector<cv::Point3f>& obj_f, const std::vector<std::vector<cv::Point2f>>& corners,
                       const std::vector<std::size_t>& found, const std::vector<std::size_t>& cal_idx, cv::Size size,
                       IntrinsicsResult& res) {
    const std::vector<cv::Point3d> obj = to_d(obj_f);
    std::vector<std::vector<cv::Point3d>> obj_cal;
    std::vector<std::vector<cv::Point2d>> img_cal;
    for (std::size_t i : cal_idx) obj_cal.push_back(obj), img_cal.push_back(to_d(corners[i]));
    cv::Matx33d K;
    cv::Vec4d D;
    std::vector<cv::Vec3d> rvecs, tvecs;
    const int flags = cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW;
    try {
        res.opencv_rms_px = cv::fisheye::calibrate(obj_cal, img_cal, size, K, D, rvecs, tvecs, flags,
                                                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12));
    } catch (const cv::Exception& e) {
        throw std::invalid_argument(std::string("the fisheye calibration did not converge (") + e.msg + ")");
    }
    std::vector<double> cal_err, eval_err;
    for (std::size_t k = 0; k < cal_idx.size(); ++k) {
        auto& ic = res.images[cal_idx[k]];
        ic.rmse_px = fisheye_rmse(obj, img_cal[k], rvecs[k], tvecs[k], K, D);
        cal_err.push_back(ic.rmse_px);
    }
    for (std::size_t i : found) {
        auto& ic = res.images[i];
        if (!ic.held_out) continue;
        const std::vector<cv::Point2d> img = to_d(corners[i]);
        std::vector<cv::Point2d> normalised;
        cv::fisheye::undistortPoints(img, normalised, K, D);
        cv::Vec3d rvec, tvec;
        if (!cv::solvePnP(obj, normalised, cv::Matx33d::eye(), cv::noArray(), rvec, tvec)) {
            ic.rejected_reason = "held out, but its board pose could not be solved";
            continue;
        }
        ic.rmse_px = fisheye_rmse(obj, img, rvec, tvec, K, D);
        eval_err.push_back(ic.rmse_px);
    }
    mean_sd(cal_err, res.calibration_mean_px, res.calibration_sd_px);
    mean_sd(eval_err, res.evaluation_mean_px, res.evaluation_sd_px);
    res.calibration_images = static_cast<int>(cal_err.size());
    res.evaluation_images = static_cast<int>(eval_err.size());
    FisheyeIntrinsics f;
    f.width = size.width;
    f.height = size.height;
    f.fx = K(0, 0), f.fy = K(1, 1), f.cx = K(0, 2), f.cy = K(1, 2);
    for (int k = 0; k < 4; ++k) f.k[k] = D[k];
    res.fisheye = f;
    res.camera.width = size.width;
    res.camera.height = size.height;
    res.camera.fx = f.fx, res.camera.fy = f.fy, res.camera.cx = f.cx, res.camera.cy = f.cy;  // distortion: see fisheye
}

}  // namespace

namespace {

/// The split, the calibration and the per-image errors, on the boards found so far.
void fit_split(IntrinsicsResult& res, const std::vector<cv::Point3f>& obj,
               const std::vector<std::vector<cv::Point2f>>& corners, cv::Size size, const IntrinsicsParams& p,
               std::size_t input_images) {
    for (auto& ic : res.images) ic.held_out = false, ic.rmse_px = 0.0;
    // Held-out split among the images with a board, reproducible for a seed.
    std::vector<std::size_t> found;
    for (std::size_t i = 0; i < res.images.size(); ++i)
        if (res.images[i].found) found.push_back(i);
    std::vector<std::size_t> order = found;
    std::mt19937_64 rng(p.seed);
    std::shuffle(order.begin(), order.end(), rng);
    const auto n_eval = static_cast<std::size_t>(std::floor(p.eval_fraction * static_cast<double>(order.size())));
    for (std::size_t k = 0; k < n_eval; ++k) res.images[order[k]].held_out = true;
    std::vector<std::vector<cv::Point3f>> obj_cal;
    std::vector<std::vector<cv::Point2f>> img_cal;
    std::vector<std::size_t> cal_idx;
    for (std::size_t i : found)
        if (!res.images[i].held_out) obj_cal.push_back(obj), img_cal.push_back(corners[i]), cal_idx.push_back(i);
    if (static_cast<int>(img_cal.size()) < p.min_calibration_images)
        throw std::invalid_argument("the board was found in " + std::to_string(found.size()) + " of " +
                                    std::to_string(input_images) + " images, " + std::to_string(img_cal.size()) +
                                    " for calibration; need at least " + std::to_string(p.min_calibration_images));
    if (p.fisheye) return calibrate_fisheye(obj, corners, found, cal_idx, size, res);
    cv::Mat K = cv::Mat::eye(3, 3, CV_64F), dist;
    std::vector<cv::Mat> rvecs, tvecs;
    const int flags = p.fix_aspect_ratio ? cv::CALIB_FIX_ASPECT_RATIO : 0;
    res.opencv_rms_px = cv::calibrateCamera(obj_cal, img_cal, size, K, dist, rvecs, tvecs, flags);
    std::vector<double> cal_err, eval_err;
    for (std::size_t k = 0; k < cal_idx.size(); ++k) {
        auto& ic = res.images[cal_idx[k]];
        ic.rmse_px = reprojection_rmse(obj, corners[cal_idx[k]], K, dist, rvecs[k], tvecs[k]);
        cal_err.push_back(ic.rmse_px);
    }
    for (std::size_t i : found) {
        auto& ic = res.images[i];
        if (!ic.held_out) continue;
        // Held out: the board's pose from these intrinsics, then the error of its corners.
        cv::Mat rvec, tvec;
        if (!cv::solvePnP(obj, corners[i], K, dist, rvec, tvec)) {
            ic.rejected_reason = "held out, but its board pose could not be solved";
            continue;
        }
        ic.rmse_px = reprojection_rmse(obj, corners[i], K, dist, rvec, tvec);
        eval_err.push_back(ic.rmse_px);
    }
    mean_sd(cal_err, res.calibration_mean_px, res.calibration_sd_px);
    mean_sd(eval_err, res.evaluation_mean_px, res.evaluation_sd_px);
    res.calibration_images = static_cast<int>(cal_err.size());
    res.evaluation_images = static_cast<int>(eval_err.size());
    PinholeIntrinsics& c = res.camera;
    c.width = size.width;
    c.height = size.height;
    c.fx = K.at<double>(0, 0), c.fy = K.at<double>(1, 1), c.cx = K.at<double>(0, 2), c.cy = K.at<double>(1, 2);
    for (int k = 0; k < 5 && k < static_cast<int>(dist.total()); ++k) c.distortion[k] = dist.at<double>(k);
}

}  // namespace

IntrinsicsResult calibrate_intrinsics(const std::vector<GrayImage>& images, const ChessboardSpec& board,
                                      const IntrinsicsParams& p, const std::function<void(int, int)>& progress) {
    if (board.cols < 2 || board.rows < 2 || !(board.square_mm > 0))
        throw std::invalid_argument("board: need at least 2x2 inner corners and a positive square size");
    if (!(p.eval_fraction >= 0.0 && p.eval_fraction < 1.0)) throw std::invalid_argument("eval fraction must be in [0, 1)");
    IntrinsicsResult res;
    const std::vector<cv::Point3f> obj = board_points(board);
    std::vector<std::vector<cv::Point2f>> corners(images.size());
    // The calibration's image size: the most common one (a stray first image must not make
    // every good one "the wrong size").
    std::map<std::pair<int, int>, int> sizes;
    for (const auto& im : images) ++sizes[{im.width, im.height}];
    cv::Size size;
    int most = 0;
    for (const auto& [wh, n] : sizes)
        if (n > most) most = n, size = cv::Size(wh.first, wh.second);
    for (std::size_t i = 0; i < images.size(); ++i) {
        const GrayImage& im = images[i];
        ImageCalibration ic;
        ic.name = im.name;
        if (cv::Size(im.width, im.height) != size) {
            ic.rejected_reason = "size " + std::to_string(im.width) + "x" + std::to_string(im.height) +
                                 " differs from the other images' " + std::to_string(size.width) + "x" +
                                 std::to_string(size.height);
        } else {
            if (auto c = detect_chessboard(im, board)) {
                ic.found = true;
                ic.corners = *c;
                for (const auto& q : *c) corners[i].emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
            } else {
                ic.rejected_reason = "the " + std::to_string(board.cols) + "x" + std::to_string(board.rows) +
                                     " board was not found";
            }
        }
        res.images.push_back(std::move(ic));
        if (progress) progress(static_cast<int>(i + 1), static_cast<int>(images.size()));
    }
    fit_split(res, obj, corners, size, p, images.size());
    // A board whose corners the fit cannot explain (a misdetection: a corner on the wrong
    // edge, a blurred frame) drags every parameter: it is rejected by name and the fit redone.
    std::vector<double> errs;
    for (const auto& ic : res.images)
        if (ic.found && !ic.held_out && ic.rmse_px > 0) errs.push_back(ic.rmse_px);
    if (p.reject_outliers && errs.size() >= 5) {
        const double median_px = median(errs), limit = std::max(p.outlier_floor_px, p.outlier_factor * median_px);
        bool any = false;
        for (auto& ic : res.images)
            if (ic.found && !ic.held_out && ic.rmse_px > limit) {
                ic.found = false;
                ic.rejected_reason = "reprojection error " + std::to_string(ic.rmse_px) + " px, over " + std::to_string(p.outlier_factor) + "x the median (" +
                                     std::to_string(median_px) + " px): a misdetected board";
                any = true;
            }
        if (any) fit_split(res, obj, corners, size, p, images.size());
    }
    return res;
}

}  // namespace easyreg
