#include "tools/fw/run_log.hpp"

#include <chrono>
#include <utility>

namespace robotenis::tools {
namespace {

// The writer wakes this often: 2 ticks' records at 1 kHz, far below the queue's 4096.
constexpr std::chrono::milliseconds kWriterPeriod{2};

constexpr const char* kHeader =
    "t,motion_t,state,segment,xd,yd,zd,x,y,z,alpha_d1,alpha_d2,alpha_d3,alpha1,alpha2,alpha3,alpha_dot1,alpha_dot2,"
    "alpha_dot3,alpha_dot_d1,alpha_dot_d2,alpha_dot_d3,tau_d1,tau_d2,tau_d3,vel_ref1,vel_ref2,vel_ref3\n";

}  // namespace

Result<std::unique_ptr<RunLog>> RunLog::open(const std::string& path, const RobotParams& params) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return make_error(Status::kIoError, "--log: cannot create '%s'", path.c_str());
  if (std::fputs(kHeader, f) < 0) {
    (void)std::fclose(f);
    return make_error(Status::kIoError, "--log: cannot write '%s'", path.c_str());
  }
  std::unique_ptr<RunLog> log(new RunLog(path, f, params));
  log->writer_ = std::thread([raw = log.get()] { raw->write_loop(); });
  return log;
}

RunLog::RunLog(std::string path, std::FILE* file, const RobotParams& params)
    : path_(std::move(path)),
      file_(file),
      period_s_(params.control_period_s),
      kin_(params),
      queue_(std::make_unique<SpscQueue<ControllerTelemetry, kQueueRecords>>()) {}

RunLog::~RunLog() { (void)close(); }

void RunLog::push(const ControllerTelemetry& t) {
  ++pushed_;
  if (!queue_->push(t)) dropped_.fetch_add(1, std::memory_order_relaxed);
}

void RunLog::write_loop() {
  while (!stop_.load(std::memory_order_acquire)) {
    drain();
    std::this_thread::sleep_for(kWriterPeriod);
  }
  drain();  // what was pushed before the stop
}

void RunLog::drain() {
  ControllerTelemetry t;
  while (queue_->pop(t)) write_row(t);
}

void RunLog::write_row(const ControllerTelemetry& t) {
  // The tool position from the encoders, as the paper measured it (the desired one where the
  // kinematics has no answer: the angles of a robot that is not assembled yet).
  const Result<Vec3> p = kin_.forward(t.alpha_rad);
  const Vec3 at = p.ok() ? *p : t.desired.p_m;
  int n = std::fprintf(file_, "%.6f,%.6f,%u,%d", static_cast<double>(t.tick) * period_s_, t.motion_time_s,
                       static_cast<unsigned>(t.state), t.segment);
  for (const Vec3* v : {&t.desired.p_m, &at, &t.alpha_d_rad, &t.alpha_rad, &t.alpha_dot_rad_s, &t.alpha_dot_d_rad_s,
                        &t.tau_d_Nm, &t.velocity_ref_rad_s}) {
    if (n >= 0) n = std::fprintf(file_, ",%.9g,%.9g,%.9g", (*v)[0], (*v)[1], (*v)[2]);
  }
  if (n < 0 || std::fputc('\n', file_) == EOF) {
    write_failed_ = true;
    return;
  }
  written_.fetch_add(1, std::memory_order_relaxed);
}

Result<void> RunLog::close() {
  if (closed_) return {};
  closed_ = true;
  stop_.store(true, std::memory_order_release);
  if (writer_.joinable()) writer_.join();
  const bool io_error = write_failed_ || std::ferror(file_) != 0;
  const bool close_failed = std::fclose(file_) != 0;
  if (io_error || close_failed) {
    return make_error(Status::kIoError, "--log: writing '%s' failed after %llu rows: the log is incomplete",
                      path_.c_str(), static_cast<unsigned long long>(written()));
  }
  return {};
}

}  // namespace robotenis::tools
