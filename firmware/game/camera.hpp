// The pinhole cameras of the vision system (SPEC section 10): a camera's pose
// from its centre and the point it looks at, the projection of a point of the
// table frame T to pixels, and the triangulation of one ball detection in each
// of two cameras back to a point of T (the midpoint of the shortest segment
// between the two viewing rays). Allocation-free.
#pragma once

#include "core/status.hpp"
#include "game/scene.hpp"

namespace robotenis::game {

struct Pixel {
  double u = 0.0;  // to the right [px]
  double v = 0.0;  // down [px]
};

class Camera {
 public:
  /// @retval kInvalidArgument  a non-finite number, a focal length or image size <= 0, the
  ///                           centre on the point it looks at, or looking straight up or down
  static Result<Camera> make(const CameraParams& p);

  /// The pixel `p_T` projects to; kOutsideWorkspace if it lies behind the camera
  /// or outside the image.
  Result<Pixel> project(const Vec3& p_T) const;
  /// The unit direction, in T, of the ray through pixel `px`.
  Vec3 ray(const Pixel& px) const;

  const Vec3& centre() const { return centre_; }
  /// Rows: the image's right, down and viewing axes, in T.
  const Mat3& rotation() const { return rotation_; }
  const CameraParams& params() const { return params_; }

 private:
  CameraParams params_{};
  Vec3 centre_ = Vec3::Zero();
  Mat3 rotation_ = Mat3::Identity();
};

struct Triangulated {
  Vec3 p_T = Vec3::Zero();
  double ray_gap_m = 0.0;  // the shortest distance between the two rays (0 for exact detections)
};

/// The point seen at `a` by camera `ca` and at `b` by camera `cb`.
/// @retval kInvalidArgument  a non-finite pixel, or (nearly) parallel rays
Result<Triangulated> triangulate(const Camera& ca, const Pixel& a, const Camera& cb, const Pixel& b);

}  // namespace robotenis::game
