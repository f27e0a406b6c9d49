// Plain numeric types shared by the core: row-major matrices map 1:1 onto C-ordered numpy arrays.
//
//   ft::Matrix positions(frames, 3 * joints);   // row t = joint 0 (x, y, z), joint 1 (x, y, z), ...
//   ft::Vec3 p = positions.row(t).segment<3>(3 * j).transpose();
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace ft {

using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;  // NB: Eigen's constructor is Quat(w, x, y, z); the API stores (w, x, y, z).

}  // namespace ft
