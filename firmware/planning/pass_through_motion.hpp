// A motion that passes through its interior waypoints without stopping, as
// the controller flies it (a MotionPath): the pieces of plan_pass_through(),
// chained in time. The pieces live in storage the caller owns (a static array
// of the program's, sized for its longest motion: about 0.2 kB a piece, three
// pieces a segment), so that a board whose RAM holds no long pass-through
// motion does not pay for one.
#pragma once

#include "planning/pass_through.hpp"
#include "trajectory/motion_path.hpp"

namespace robotenis {

/// The pieces a motion of `waypoints` waypoints needs at most.
constexpr int pass_through_pieces_for(int waypoints) { return waypoints > 1 ? kPiecesPerSegment * (waypoints - 1) : 0; }

class PassThroughMotion final : public MotionPath {
 public:
  /// Pieces go to `storage` (capacity `capacity`), which must outlive this object.
  PassThroughMotion(PlannedPiece* storage, int capacity) : pieces_(storage), capacity_(storage ? capacity : 0) {}

  /// Plans the motion through `count` waypoints under `limits`.
  /// @retval plan_pass_through()'s errors (kInvalidArgument naming the segment,
  ///         kCapacityExceeded when the storage is too small); on error the motion is empty
  Result<void> plan(const Vec3* waypoints_m, int count, const PassThroughLimits& limits);

  double duration_s() const override { return count_ > 0 ? start_s(count_) : 0.0; }
  int segment_count() const override { return segments_; }
  int piece_count() const override { return count_; }
  double piece_start_s(int i) const override { return start_s(i); }
  int segment_of_piece(int i) const override { return pieces_[i].segment; }
  int piece_at(double t_s, int hint) const override;
  CartesianSample eval(double t_s, int hint) const override;
  Vec3 start_point() const override { return count_ > 0 ? pieces_[0].poly.start() : Vec3::Zero(); }
  Vec3 end_point() const override { return count_ > 0 ? pieces_[count_ - 1].poly.end() : Vec3::Zero(); }

  const PlannedPiece& piece(int i) const { return pieces_[i]; }

 private:
  double start_s(int i) const {
    return i < count_ ? pieces_[i].start_s : pieces_[count_ - 1].start_s + pieces_[count_ - 1].poly.duration_s();
  }
  int search(double t_s) const;

  PlannedPiece* pieces_ = nullptr;
  int capacity_ = 0;
  int count_ = 0;
  int segments_ = 0;
};

}  // namespace robotenis
