// Rotation conversions (DESIGN §3): axis-angle ↔ quaternion (w, x, y, z; Hamilton) ↔ matrix ↔ 6D, slerp.
//
//   ft::Quat q = ft::quat_from_axis_angle({0, 1.57, 0});    // 90° about +Y
//   ft::Vec6 six = ft::rot6d_from_matrix(q.toRotationMatrix());  // (M00, M10, M20, M01, M11, M21)
//   ft::Mat3 m = ft::matrix_from_rot6d(six);                 // Gram–Schmidt back to a rotation
//   ft::Quat mid = ft::slerp(q0, q1, 0.5);                   // shortest path
//
// Batched forms work on ft::Matrix rows: N×3 axis-angle ↔ N×4 quaternions, N×4 ↔ N×6.
#pragma once

#include <vector>

#include "freetalker/base/types.h"

namespace ft {

using Vec6 = Eigen::Matrix<double, 6, 1>;

Quat quat_from_axis_angle(const Vec3& axis_angle);
Vec3 axis_angle_from_quat(const Quat& q);  // angle in [0, π]
Quat quat_from_matrix(const Mat3& m);
Vec6 rot6d_from_matrix(const Mat3& m);
Mat3 matrix_from_rot6d(const Vec6& six);   // Gram–Schmidt; throws ft::Error on degenerate input
Quat slerp(const Quat& a, const Quat& b, double t);  // shortest arc, t in [0, 1]
Quat quat_about_y(double angle);           // rotation by `angle` radians about +Y
double angle_between(const Quat& a, const Quat& b);  // geodesic angle in radians, [0, π]
// Kabsch: the rotation R with R·from_k ≈ to_k in least squares (no scaling, never a reflection).
Mat3 kabsch_rotation(const std::vector<Vec3>& from, const std::vector<Vec3>& to);
// The same on unit directions (each vector normalised first), as a quaternion: bone-direction fits.
Quat align_directions(const std::vector<Vec3>& from, const std::vector<Vec3>& to);

// (w, x, y, z) packing used by every ft::Matrix of quaternions.
inline Quat quat_from_wxyz(const double* p) { return Quat(p[0], p[1], p[2], p[3]); }
inline void quat_to_wxyz(const Quat& q, double* p) { p[0] = q.w(); p[1] = q.x(); p[2] = q.y(); p[3] = q.z(); }

// Batched: each row of the input is one rotation, or a row holds many (N×3k → N×4k and so on).
Matrix quats_from_axis_angles(const Matrix& aa);   // N×3k → N×4k
Matrix axis_angles_from_quats(const Matrix& q);    // N×4k → N×3k
Matrix rot6d_from_quats(const Matrix& q);          // N×4k → N×6k
Matrix quats_from_rot6d(const Matrix& six);        // N×6k → N×4k

}  // namespace ft
