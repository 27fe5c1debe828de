#include "server/output_axes.hpp"


namespace legik::server {
namespace {

// A bend whose |a × b| is below this fraction of |a| |b| (about 0.06°) is straight.
constexpr double kStraight = 1e-3;

// The normal of the first bend of the chain that is not straight; nullopt if there is none.
std::optional<Vec3> bend_axis(const ChainFrame& c) noexcept {
  for (std::size_t j = 1; j + 1 < c.joint_count; ++j) {
    const Vec3 a = c.pos[j] - c.pos[j - 1];
    const Vec3 b = c.pos[j + 1] - c.pos[j];
    const Vec3 n = a.cross(b);
    if (n.allFinite() && n.norm() > kStraight * a.norm() * b.norm()) return n.normalized();
  }
  return std::nullopt;
}

}  // namespace

std::optional<UpAxis> parse_up_axis(std::string_view text) noexcept {
  if (text == "+y") return UpAxis::Y;
  if (text == "+z") return UpAxis::Z;
  return std::nullopt;
}

std::string_view to_string(UpAxis up) noexcept { return up == UpAxis::Y ? "+y" : "+z"; }

Mat3 up_rotation(UpAxis from, UpAxis to) noexcept {
  Mat3 r = Mat3::Identity();
  if (from == UpAxis::Z && to == UpAxis::Y) {
    r << 1, 0, 0,  //
        0, 0, 1,   //
        0, -1, 0;
  } else if (from == UpAxis::Y && to == UpAxis::Z) {
    r << 1, 0, 0,  //
        0, 0, -1,  //
        0, 1, 0;
  }
  return r;
}

void rotate_positions(const Mat3& r, std::vector<ChainFrame>& chains) noexcept {
  for (ChainFrame& c : chains) {
    for (std::size_t j = 0; j < c.joint_count; ++j) {
      c.pos[j] = r * c.pos[j];
      c.measured[j] = r * c.measured[j];
      c.estimate[j] = r * c.estimate[j];
    }
  }
}

void fill_segment_orientations(ChainFrame& c) noexcept {
  c.quat = no_quats();
  if (c.status == SolveStatus::InvalidInput) return;
  const auto axis = bend_axis(c);
  if (!axis) return;
  for (std::size_t j = 0; j + 1 < c.joint_count; ++j) {
    const Vec3 seg = c.pos[j + 1] - c.pos[j];
    if (!(seg.norm() > 0.0)) continue;
    const Vec3 y = seg.normalized();
    const Vec3 x_raw = *axis - axis->dot(y) * y;
    if (!(x_raw.norm() > kStraight)) continue;  // the segment runs along the bend axis
    Mat3 r;
    r.col(0) = x_raw.normalized();
    r.col(1) = y;
    r.col(2) = r.col(0).cross(y);
    c.quat[j] = Quat(r).normalized();
  }
}

}  // namespace legik::server
