// Action descriptor and the softmax-regression classifier of action_classifier.h.
#include "freetalker/eval/action_classifier.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "freetalker/base/error.h"

namespace ft {
namespace {

constexpr int kJointCount = 55;
constexpr int kPelvis = 0, kLeftHip = 1, kRightHip = 2, kHead = 15, kLeftEye = 23, kRightEye = 24;
constexpr int kLeftWrist = 20, kRightWrist = 21;
// head, neck, shoulders, elbows, wrists, knees, ankles
constexpr int kBodyJoints[] = {15, 12, 16, 17, 18, 19, 20, 21, 4, 5, 7, 8};
constexpr int kChannels = 3 + 1 + 12 * 3 + 3 + 3 + 1;
constexpr int kStatsPerChannel = 9;

Vec3 joint(const Matrix& p, int t, int j) { return p.row(t).segment<3>(3 * j).transpose(); }

// Heading (yaw about +Y) of the hips' normal: the direction the pelvis faces.
double heading(const Matrix& p, int t) {
  const Vec3 across = joint(p, t, kLeftHip) - joint(p, t, kRightHip);
  // facing = across × up = (−across.z, 0, across.x); yaw = atan2(facing.x, facing.z), 0 = facing +Z
  return std::atan2(-across.z(), across.x());
}

// Rotates a world vector by −yaw about +Y (into a frame whose forward is the body's).
Vec3 unrotate(const Vec3& v, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * v.x() - s * v.z(), v.y(), s * v.x() + c * v.z()};
}

}  // namespace

Eigen::RowVectorXd action_descriptor(const Matrix& positions, double fps) {
  if (positions.cols() != 3 * kJointCount)
    throw Error("action_descriptor: positions need " + std::to_string(3 * kJointCount) + " columns (SMPL-X joints), got " +
                std::to_string(positions.cols()));
  if (positions.rows() < 4) throw Error("action_descriptor: positions need at least 4 frames, got " + std::to_string(positions.rows()));
  if (!(fps > 0)) throw Error("action_descriptor: fps must be positive");
  const int frames = int(positions.rows());
  Matrix channel(frames, kChannels);
  const Vec3 start = joint(positions, 0, kPelvis);
  const double yaw0 = heading(positions, 0);
  double unwrapped = 0, previous = yaw0;
  for (int t = 0; t < frames; ++t) {
    const double yaw = heading(positions, t);
    double step = yaw - previous;
    while (step > M_PI) step -= 2 * M_PI;
    while (step < -M_PI) step += 2 * M_PI;
    if (t > 0) unwrapped += step;
    previous = yaw;
    const Vec3 pelvis = joint(positions, t, kPelvis);
    const Vec3 travel = unrotate(pelvis - start, yaw0);
    int c = 0;
    channel(t, c++) = travel.x();
    channel(t, c++) = travel.z();
    channel(t, c++) = pelvis.y();
    channel(t, c++) = unwrapped;
    for (int j : kBodyJoints) {
      const Vec3 r = unrotate(joint(positions, t, j) - pelvis, yaw);
      channel(t, c++) = r.x(), channel(t, c++) = r.y(), channel(t, c++) = r.z();
    }
    const Vec3 head = joint(positions, t, kHead);
    const Vec3 eyes = unrotate(0.5 * (joint(positions, t, kLeftEye) + joint(positions, t, kRightEye)) - head, yaw);
    const Vec3 across = unrotate(joint(positions, t, kLeftEye) - joint(positions, t, kRightEye), yaw);
    channel(t, c++) = eyes.x(), channel(t, c++) = eyes.y(), channel(t, c++) = eyes.z();
    channel(t, c++) = across.x(), channel(t, c++) = across.y(), channel(t, c++) = across.z();
    channel(t, c++) = (joint(positions, t, kLeftWrist) - joint(positions, t, kRightWrist)).norm();
  }
  Eigen::RowVectorXd out(kChannels * kStatsPerChannel);
  const auto at_fraction = [&](int c, double f) {
    const double x = f * (frames - 1);
    const int a = int(std::floor(x)), b = std::min(frames - 1, a + 1);
    return channel(a, c) + (x - a) * (channel(b, c) - channel(a, c));
  };
  for (int c = 0; c < kChannels; ++c) {
    const auto col = channel.col(c);
    const double mean = col.mean();
    const double var = (col.array() - mean).square().mean();
    double moved = 0;
    for (int t = 1; t < frames; ++t) moved += std::abs(col(t) - col(t - 1));
    const int o = c * kStatsPerChannel;
    out(o + 0) = mean;
    out(o + 1) = std::sqrt(var);
    out(o + 2) = col.minCoeff();
    out(o + 3) = col.maxCoeff();
    out(o + 4) = col(frames - 1) - col(0);
    out(o + 5) = moved / (frames - 1) * fps;  // per second, so any frame rate compares
    out(o + 6) = at_fraction(c, 0.25);
    out(o + 7) = at_fraction(c, 0.5);
    out(o + 8) = at_fraction(c, 0.75);
  }
  return out;
}

void ActionClassifierConfig::validate() const {
  if (iterations < 1) throw Error("ActionClassifierConfig: 'iterations' must be ≥ 1");
  if (!(learning_rate > 0)) throw Error("ActionClassifierConfig: 'learning_rate' must be positive");
  if (!(l2 >= 0)) throw Error("ActionClassifierConfig: 'l2' must be ≥ 0");
}

ActionClassifier ActionClassifier::train(const std::vector<Matrix>& clips, const std::vector<std::string>& labels, double fps,
                                         const ActionClassifierConfig& config) {
  config.validate();
  if (clips.size() != labels.size())
    throw Error("ActionClassifier: " + std::to_string(clips.size()) + " clips but " + std::to_string(labels.size()) + " labels");
  ActionClassifier c;
  c.fps_ = fps;
  c.classes_ = labels;
  std::sort(c.classes_.begin(), c.classes_.end());
  c.classes_.erase(std::unique(c.classes_.begin(), c.classes_.end()), c.classes_.end());
  if (c.classes_.size() < 2) throw Error("ActionClassifier: need at least two distinct labels");
  const int n = int(clips.size()), k = int(c.classes_.size());

  Matrix x;
  std::vector<int> y(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    Eigen::RowVectorXd d;
    try {
      d = action_descriptor(clips[size_t(i)], fps);
    } catch (const Error& e) {
      throw Error("ActionClassifier: clip " + std::to_string(i) + " ('" + labels[size_t(i)] + "'): " + e.what());
    }
    if (i == 0) x.resize(n, d.size());
    x.row(i) = d;
    y[size_t(i)] = c.class_index(labels[size_t(i)]);
  }
  c.mean_ = x.colwise().mean();
  c.scale_ = ((x.rowwise() - c.mean_).array().square().colwise().mean()).sqrt().max(1e-9).matrix();
  const Matrix z = ((x.rowwise() - c.mean_).array().rowwise() / c.scale_.array()).matrix();

  // Class-balanced sample weights: every class carries the same total weight.
  std::vector<int> count(size_t(k), 0);
  for (int label : y) ++count[size_t(label)];
  Eigen::VectorXd w(n);
  for (int i = 0; i < n; ++i) w(i) = double(n) / (k * count[size_t(y[size_t(i)])]);
  w /= w.sum();

  const int d = int(z.cols());
  c.weights_ = Matrix::Zero(d, k);
  c.bias_ = Eigen::RowVectorXd::Zero(k);
  Matrix m_w = Matrix::Zero(d, k), v_w = Matrix::Zero(d, k);
  Eigen::RowVectorXd m_b = Eigen::RowVectorXd::Zero(k), v_b = Eigen::RowVectorXd::Zero(k);
  const double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  Matrix probs(n, k);
  for (int it = 1; it <= config.iterations; ++it) {
    probs = (z * c.weights_).rowwise() + c.bias_;
    for (int i = 0; i < n; ++i) {
      const double top = probs.row(i).maxCoeff();
      probs.row(i) = (probs.row(i).array() - top).exp();
      probs.row(i) /= probs.row(i).sum();
    }
    Matrix residual = probs;
    for (int i = 0; i < n; ++i) residual(i, y[size_t(i)]) -= 1.0;
    residual.array().colwise() *= w.array();
    const Matrix grad_w = z.transpose() * residual + config.l2 * c.weights_;
    const Eigen::RowVectorXd grad_b = residual.colwise().sum();
    const double correction1 = 1 - std::pow(beta1, it), correction2 = 1 - std::pow(beta2, it);
    m_w = beta1 * m_w + (1 - beta1) * grad_w;
    v_w = beta2 * v_w + (1 - beta2) * grad_w.cwiseProduct(grad_w);
    m_b = beta1 * m_b + (1 - beta1) * grad_b;
    v_b = beta2 * v_b + (1 - beta2) * grad_b.cwiseProduct(grad_b);
    c.weights_.array() -= config.learning_rate * (m_w.array() / correction1) / ((v_w.array() / correction2).sqrt() + eps);
    c.bias_.array() -= config.learning_rate * (m_b.array() / correction1) / ((v_b.array() / correction2).sqrt() + eps);
  }
  int right = 0;
  for (int i = 0; i < n; ++i) {
    Eigen::Index best;
    ((z.row(i) * c.weights_) + c.bias_).maxCoeff(&best);
    right += int(best) == y[size_t(i)];
  }
  c.training_accuracy_ = double(right) / n;
  return c;
}

int ActionClassifier::class_index(const std::string& label) const {
  const auto it = std::lower_bound(classes_.begin(), classes_.end(), label);
  return (it != classes_.end() && *it == label) ? int(it - classes_.begin()) : -1;
}

Eigen::VectorXd ActionClassifier::probabilities(const Matrix& positions) const {
  const Eigen::RowVectorXd z = ((action_descriptor(positions, fps_) - mean_).array() / scale_.array()).matrix();
  Eigen::RowVectorXd logits = z * weights_ + bias_;
  logits = (logits.array() - logits.maxCoeff()).exp().matrix();
  return (logits / logits.sum()).transpose();
}

std::string ActionClassifier::predict(const Matrix& positions) const {
  Eigen::Index best;
  probabilities(positions).maxCoeff(&best);
  return classes_[size_t(best)];
}

}  // namespace ft
