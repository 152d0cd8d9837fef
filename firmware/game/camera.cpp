#include "game/camera.hpp"

#include <Eigen/Geometry>  // cross(), which Eigen/Core only declares
#include <cmath>

#include <Eigen/Geometry>

namespace robotenis::game {

namespace {

bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

}  // namespace

Result<Camera> Camera::make(const CameraParams& p) {
  if (!finite(p.centre_T) || !finite(p.look_at_T)) {
    return make_error(Status::kInvalidArgument, "camera: a non-finite centre or look-at point");
  }
  if (!(p.focal_px > 0.0) || !(p.width_px > 0.0) || !(p.height_px > 0.0) || !std::isfinite(p.focal_px) ||
      !std::isfinite(p.width_px) || !std::isfinite(p.height_px)) {
    return make_error(Status::kInvalidArgument, "camera: the focal length and image size must be > 0");
  }
  const Vec3 view = p.look_at_T - p.centre_T;
  if (view.norm() < 1e-9) return make_error(Status::kInvalidArgument, "camera: the centre is the look-at point");
  const Vec3 forward = view.normalized();
  const Vec3 right_raw = forward.cross(Vec3::UnitZ());
  if (right_raw.norm() < 1e-6) {
    return make_error(Status::kInvalidArgument, "camera: looking straight up or down (the image has no up)");
  }
  const Vec3 right = right_raw.normalized();
  const Vec3 down = forward.cross(right);
  Camera c;
  c.params_ = p;
  c.centre_ = p.centre_T;
  c.rotation_.row(0) = right.transpose();
  c.rotation_.row(1) = down.transpose();
  c.rotation_.row(2) = forward.transpose();
  return c;
}

Result<Pixel> Camera::project(const Vec3& p_T) const {
  const Vec3 q = rotation_ * (p_T - centre_);
  if (!(q.z() > 1e-6)) return make_error(Status::kOutsideWorkspace, "camera: the point is behind the camera");
  const Pixel px{0.5 * params_.width_px + params_.focal_px * q.x() / q.z(),
                 0.5 * params_.height_px + params_.focal_px * q.y() / q.z()};
  if (!(px.u >= 0.0 && px.u <= params_.width_px && px.v >= 0.0 && px.v <= params_.height_px)) {
    return make_error(Status::kOutsideWorkspace, "camera: the point projects outside the image");
  }
  return px;
}

Vec3 Camera::ray(const Pixel& px) const {
  const Vec3 d((px.u - 0.5 * params_.width_px) / params_.focal_px, (px.v - 0.5 * params_.height_px) / params_.focal_px,
               1.0);
  return (rotation_.transpose() * d).normalized();
}

Result<Triangulated> triangulate(const Camera& ca, const Pixel& a, const Camera& cb, const Pixel& b) {
  if (!std::isfinite(a.u) || !std::isfinite(a.v) || !std::isfinite(b.u) || !std::isfinite(b.v)) {
    return make_error(Status::kInvalidArgument, "triangulation: a non-finite pixel");
  }
  // The closest points c_a + s d_a and c_b + t d_b: the 2x2 normal equations.
  const Vec3 da = ca.ray(a);
  const Vec3 db = cb.ray(b);
  const Vec3 w = ca.centre() - cb.centre();
  const double k = da.dot(db);
  const double den = 1.0 - k * k;
  constexpr double kParallel = 1e-12;  // 1 - cos^2 of the rays' angle: below 1e-6 rad they are parallel
  if (den < kParallel) return make_error(Status::kInvalidArgument, "triangulation: the rays are parallel");
  const double s = (k * db.dot(w) - da.dot(w)) / den;
  const double t = (db.dot(w) - k * da.dot(w)) / den;
  const Vec3 pa = ca.centre() + s * da;
  const Vec3 pb = cb.centre() + t * db;
  return Triangulated{0.5 * (pa + pb), (pa - pb).norm()};
}

}  // namespace robotenis::game
