#include "freetalker/motion/rotations.h"

#include <Eigen/SVD>

#include <cmath>
#include <string>

#include "freetalker/base/error.h"

namespace ft {

Quat quat_from_axis_angle(const Vec3& axis_angle) {
  const double angle = axis_angle.norm();
  if (angle < 1e-12) {
    // First-order expansion keeps tiny rotations differentiable-looking instead of snapping to identity.
    Quat q(1.0, 0.5 * axis_angle.x(), 0.5 * axis_angle.y(), 0.5 * axis_angle.z());
    return q.normalized();
  }
  return Quat(Eigen::AngleAxisd(angle, axis_angle / angle));
}

Vec3 axis_angle_from_quat(const Quat& q_in) {
  Quat q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // same rotation; keeps the angle in [0, π]
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;  // small-angle limit of 2·atan2(s, w)·v/s
  const double angle = 2.0 * std::atan2(s, q.w());
  return v * (angle / s);
}

Quat quat_from_matrix(const Mat3& m) {
  Quat q(m);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}

Vec6 rot6d_from_matrix(const Mat3& m) {
  Vec6 six;
  six << m(0, 0), m(1, 0), m(2, 0), m(0, 1), m(1, 1), m(2, 1);
  return six;
}

Mat3 matrix_from_rot6d(const Vec6& six) {
  const Vec3 a = six.head<3>();
  const Vec3 b = six.tail<3>();
  const double na = a.norm();
  if (!(na > 1e-12)) throw Error("6D rotation: first column has zero or non-finite length");
  const Vec3 x = a / na;
  Vec3 z = x.cross(b);
  const double nz = z.norm();
  if (!(nz > 1e-12)) throw Error("6D rotation: columns are parallel or non-finite");
  z /= nz;
  const Vec3 y = z.cross(x);
  Mat3 m;
  m.col(0) = x;
  m.col(1) = y;
  m.col(2) = z;
  return m;
}

Quat slerp(const Quat& a, const Quat& b, double t) {
  // Eigen's slerp already takes the shortest arc and handles near-parallel inputs.
  return a.slerp(t, b).normalized();
}

Quat quat_about_y(double angle) { return Quat(std::cos(0.5 * angle), 0.0, std::sin(0.5 * angle), 0.0); }

double angle_between(const Quat& a, const Quat& b) {
  // atan2 of |a − b| and |a + b| stays accurate for tiny angles, where acos(dot) loses ~1e-8 rad.
  const Vec4 qa = a.normalized().coeffs();
  Vec4 qb = b.normalized().coeffs();
  if (qa.dot(qb) < 0) qb = -qb;
  return 2.0 * std::atan2((qa - qb).norm(), (qa + qb).norm());
}

namespace {

void require_columns(const Matrix& m, int per_item, const char* what) {
  if (m.cols() % per_item != 0)
    throw Error(std::string(what) + ": expected a multiple of " + std::to_string(per_item) + " columns, got " +
                std::to_string(m.cols()));
}

}  // namespace

Matrix quats_from_axis_angles(const Matrix& aa) {
  require_columns(aa, 3, "axis-angle array");
  const Eigen::Index k = aa.cols() / 3;
  Matrix out(aa.rows(), 4 * k);
  for (Eigen::Index r = 0; r < aa.rows(); ++r)
    for (Eigen::Index j = 0; j < k; ++j)
      quat_to_wxyz(quat_from_axis_angle(aa.block<1, 3>(r, 3 * j).transpose()), &out(r, 4 * j));
  return out;
}

Matrix axis_angles_from_quats(const Matrix& q) {
  require_columns(q, 4, "quaternion array");
  const Eigen::Index k = q.cols() / 4;
  Matrix out(q.rows(), 3 * k);
  for (Eigen::Index r = 0; r < q.rows(); ++r)
    for (Eigen::Index j = 0; j < k; ++j)
      out.block<1, 3>(r, 3 * j) = axis_angle_from_quat(quat_from_wxyz(&q(r, 4 * j))).transpose();
  return out;
}

Matrix rot6d_from_quats(const Matrix& q) {
  require_columns(q, 4, "quaternion array");
  const Eigen::Index k = q.cols() / 4;
  Matrix out(q.rows(), 6 * k);
  for (Eigen::Index r = 0; r < q.rows(); ++r)
    for (Eigen::Index j = 0; j < k; ++j)
      out.block<1, 6>(r, 6 * j) =
          rot6d_from_matrix(quat_from_wxyz(&q(r, 4 * j)).normalized().toRotationMatrix()).transpose();
  return out;
}

Matrix quats_from_rot6d(const Matrix& six) {
  require_columns(six, 6, "6D rotation array");
  const Eigen::Index k = six.cols() / 6;
  Matrix out(six.rows(), 4 * k);
  for (Eigen::Index r = 0; r < six.rows(); ++r)
    for (Eigen::Index j = 0; j < k; ++j)
      quat_to_wxyz(quat_from_matrix(matrix_from_rot6d(six.block<1, 6>(r, 6 * j).transpose())), &out(r, 4 * j));
  return out;
}

Mat3 kabsch_rotation(const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
  Mat3 h = Mat3::Zero();
  for (std::size_t k = 0; k < from.size() && k < to.size(); ++k) h += to[k] * from[k].transpose();
  Eigen::JacobiSVD<Mat3> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 d = Mat3::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

Quat align_directions(const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
  std::vector<Vec3> a, b;
  for (const Vec3& v : from) a.push_back(v.normalized());
  for (const Vec3& v : to) b.push_back(v.normalized());
  return Quat(kabsch_rotation(a, b)).normalized();
}

}  // namespace ft
