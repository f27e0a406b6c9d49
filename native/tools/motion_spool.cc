#include "motion_spool.h"

#include <unistd.h>

#include <cerrno>
#include <map>
#include <system_error>

#include "freetalker/base/error.h"
#include "freetalker/io/bvh.h"
#include "freetalker/io/smplx_npz.h"
#include "freetalker/motion/skeleton.h"

namespace ft::cli {
namespace fs = std::filesystem;

namespace {

std::string reason() { return std::error_code(errno, std::generic_category()).message(); }

}  // namespace

MotionSpool::MotionSpool(const std::string& beside, bool npz, bool bvh) : npz_(npz), bvh_(bvh) {
  const fs::path target = fs::absolute(beside);
  dir_ = target.parent_path() / ("." + target.filename().string() + ".spool-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::create_directory(dir_, ec);
  if (ec) throw Error(dir_.string() + ": cannot create the spool folder (" + ec.message() + ")");
}

MotionSpool::~MotionSpool() {
  poses_.reset(), trans_.reset(), joints_.reset(), features_.reset();
  lines_.close();
  std::error_code ec;
  fs::remove_all(dir_, ec);
}

MotionSink MotionSpool::sink() {
  MotionSink s;
  s.start = [this](int frames, int model_rows) { start(frames, model_rows); };
  s.frames = [this](int first, const MotionClip& chunk, const Matrix& positions) { frames(first, chunk, positions); };
  s.features = [this](int, const MatrixF& rows) { features(rows); };
  return s;
}

void MotionSpool::start(int frames, int model_rows) {
  frames_ = frames;
  const auto f = std::size_t(frames);
  if (npz_) {
    poses_ = std::make_unique<NpyStreamWriter>((dir_ / "poses.npy").string(), NpyDType::f64, std::vector<std::size_t>{f, 165});
    trans_ = std::make_unique<NpyStreamWriter>((dir_ / "trans.npy").string(), NpyDType::f64, std::vector<std::size_t>{f, 3});
    joints_ = std::make_unique<NpyStreamWriter>((dir_ / "joints.npy").string(), NpyDType::f32,
                                                std::vector<std::size_t>{f, 55, 3});
    features_ = std::make_unique<NpyStreamWriter>((dir_ / "features.npy").string(), NpyDType::f32,
                                                  std::vector<std::size_t>{std::size_t(model_rows), 659});
  }
  if (bvh_) {
    lines_.open(dir_ / "motion.txt", std::ios::binary | std::ios::trunc);
    if (!lines_) throw Error((dir_ / "motion.txt").string() + ": cannot write (" + reason() + ")");
  }
}

// The members the in-memory writer makes (io/smplx_npz.h + joints), for this chunk's rows.
void MotionSpool::frames(int, const MotionClip& chunk, const Matrix& positions) {
  fps_ = chunk.fps;
  if (npz_) {
    SmplxMotion motion;
    motion.clip = chunk;
    const NpzFile members = smplx_npz_members(motion, "npz");
    poses_->append(members.at("poses"));
    trans_->append(members.at("trans"));
    const auto n = std::size_t(chunk.frames());
    joints_->append(NpyArray::from_values({n, 55, 3}, std::vector<double>(positions.data(), positions.data() + positions.size()),
                                          NpyDType::f32));
  }
  if (bvh_) {
    const BvhFile bvh = smplx_bvh(Skeleton::smplx_neutral(), chunk);
    if (bvh_header_.empty()) bvh_header_ = format_bvh_header(bvh, frames_);
    std::string text;
    append_bvh_frames(text, bvh);
    if (!lines_.write(text.data(), std::streamsize(text.size())))
      throw Error((dir_ / "motion.txt").string() + ": cannot write (" + reason() + ")");
  }
}

void MotionSpool::features(const MatrixF& rows) {
  if (npz_) features_->append(NpyArray::from_matrix(rows.cast<double>(), NpyDType::f32));
}

void MotionSpool::write_npz(const std::string& path, const GeneratedMotion& streamed) {
  poses_->close(), trans_->close(), joints_->close(), features_->close();
  SmplxMotion one;  // the scalar members, as the in-memory writer makes them
  one.clip = MotionClip(1, 55, fps_);
  const NpzFile scalars = smplx_npz_members(one, path);
  std::vector<std::pair<std::string, std::string>> members;
  for (const auto& [key, array] : scalars) {
    if (key == "poses" || key == "trans") continue;
    write_npy((dir_ / (key + ".npy")).string(), array);
  }
  const std::vector<int>& segment = streamed.frame_segment;
  write_npy((dir_ / "segment.npy").string(),
            NpyArray::from_values({segment.size()}, std::vector<double>(segment.begin(), segment.end()), NpyDType::i32));
  // The in-memory writer's order: an NpzFile is a std::map, so members go in key order.
  std::map<std::string, std::string> by_key;
  for (const auto& entry : fs::directory_iterator(dir_))
    if (entry.path().extension() == ".npy") by_key[entry.path().stem().string()] = entry.path().string();
  for (const auto& [key, file] : by_key) members.emplace_back(key, file);
  write_npz_from_files(path, members, /*compress=*/true);
}

void MotionSpool::write_bvh(const std::string& path) {
  lines_.close();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  std::ifstream lines(dir_ / "motion.txt", std::ios::binary);
  out << bvh_header_ << lines.rdbuf();
  out.flush();
  if (!out) throw Error(path + ": cannot write (" + reason() + ")");
}

}  // namespace ft::cli
