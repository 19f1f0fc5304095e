// The calibration's durable record: every point the Levenberg-Marquardt
// iterations evaluate (its residuals, modelled observations and, once
// computed, its Jacobian) kept as one sealed file (solver/io/sealed_file.h)
// in a directory, so that a calibration killed at any point and run again
// with the same store replays the points it had finished instead of
// running the model again. Ceres is deterministic, so the replayed run
// asks for the same points in the same order and ends bit for bit where
// the uninterrupted run would.
//
// A point's file is named by the XXH3-64 of the store's key and the point's
// parameter bytes, and holds both: a file of another key or point (a hash
// collision), or one that is torn or corrupt, is not used (the point is
// computed again and the file replaced), so nothing wrong is ever read.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>

namespace rowflow::calibration {

class PointStore {
 public:
  // `dir` is created if missing, and the temporaries a killed writer left
  // in it are removed (the caller holds the run directory's lock). `key`:
  // whatever else decides a point's results (the study's fingerprint, the
  // draw): points of another key are never answered.
  PointStore(std::filesystem::path dir, std::string key);

  // The stored bytes of point z, if a sound file of this key and z exists.
  std::optional<std::string> Load(const Eigen::VectorXd& z);
  // Keeps `bytes` for z (atomically; std::runtime_error naming the file on
  // an I/O failure).
  void Save(const Eigen::VectorXd& z, const std::string& bytes) const;

  int loaded() const { return loaded_; }      // points answered from the store
  int rejected() const { return rejected_; }  // files found but not sound: computed again

 private:
  std::filesystem::path PathOf(const Eigen::VectorXd& z) const;
  std::string Header(const Eigen::VectorXd& z) const;
  std::filesystem::path dir_;
  std::string key_;
  int loaded_ = 0, rejected_ = 0;
};

}  // namespace rowflow::calibration
