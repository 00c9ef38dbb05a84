// A stand-in for the trigger Arduino on a pseudo-terminal pair: it speaks the line protocol of
// tools/arduino/df3d_trigger (HELLO, START, STATUS, DONE, STOP) with the sketch's timing, so that
// the host side runs exactly as against the board. Header-only, for the capture tests.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>

namespace df3d::capture::emulation {

struct EmulatorOptions {
  bool answer_hello = true;
  // Falls silent (no STATUS, no DONE) once this many pulses are sent; -1: never.
  std::int64_t silent_after = -1;
  double status_interval_s = 1.0;
};

class ArduinoEmulator {
 public:
  explicit ArduinoEmulator(EmulatorOptions options = {}) : options_(options) {
    char name[256] = {};
    termios tio{};
    ::cfmakeraw(&tio);
    if (::openpty(&master_, &slave_, name, &tio, nullptr) != 0) return;
    port_ = name;
    thread_ = std::thread([this] { Run(); });
  }
  ~ArduinoEmulator() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    if (master_ >= 0) ::close(master_);
    if (slave_ >= 0) ::close(slave_);
  }
  ArduinoEmulator(const ArduinoEmulator&) = delete;
  ArduinoEmulator& operator=(const ArduinoEmulator&) = delete;

  // The port the host opens (/dev/pts/N).
  const std::string& port() const { return port_; }
  std::int64_t pulses() const { return pulses_.load(); }
  // The last START line's arguments.
  std::string start_line() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return start_line_;
  }

 private:
  using Clock = std::chrono::steady_clock;

  void Send(const std::string& line) {
    const std::string data = line + "\r\n";  // Serial.println ends lines so
    (void)!::write(master_, data.data(), data.size());
  }

  void Handle(const std::string& line) {
    std::istringstream words(line);
    std::string command;
    words >> command;
    if (command == "HELLO") {
      if (options_.answer_hello) Send("DF3D-TRIGGER 1");
    } else if (command == "START") {
      double fps = 0;
      words >> fps >> frames_ >> led_on_ >> led_off_;
      if (!words || fps <= 0 || frames_ <= 0) {
        Send("ERR bad START");
        return;
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        start_line_ = line;
      }
      period_s_ = 1.0 / fps;
      running_ = true;
      started_ = Clock::now();
      last_status_ = started_;
      pulses_ = 0;
      Send("OK " + std::to_string(frames_));
    } else if (command == "STOP") {
      running_ = false;
      Send("STOPPED " + std::to_string(pulses_.load()));
    } else {
      Send("ERR unknown command");
    }
  }

  void Run() {
    std::string buffer;
    while (!stop_) {
      pollfd p{master_, POLLIN, 0};
      if (::poll(&p, 1, 5) > 0 && (p.revents & POLLIN)) {
        char chunk[256];
        const ssize_t n = ::read(master_, chunk, sizeof chunk);
        if (n > 0) buffer.append(chunk, static_cast<std::size_t>(n));
        std::size_t end;
        while ((end = buffer.find('\n')) != std::string::npos) {
          Handle(buffer.substr(0, end));
          buffer.erase(0, end + 1);
        }
      }
      if (!running_) continue;
      const double elapsed = std::chrono::duration<double>(Clock::now() - started_).count();
      pulses_ = std::min<std::int64_t>(frames_, static_cast<std::int64_t>(elapsed / period_s_) + 1);
      const bool silent = options_.silent_after >= 0 && pulses_ >= options_.silent_after;
      if (silent) continue;
      const bool led = pulses_ > led_on_ && pulses_ <= led_off_;
      if (pulses_ >= frames_) {
        running_ = false;
        Send("DONE " + std::to_string(pulses_.load()));
      } else if (std::chrono::duration<double>(Clock::now() - last_status_).count() >=
                 options_.status_interval_s) {
        last_status_ = Clock::now();
        Send("STATUS " + std::to_string(pulses_.load()) + (led ? " 1" : " 0"));
      }
    }
  }

  EmulatorOptions options_;
  int master_ = -1;
  int slave_ = -1;
  std::string port_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> pulses_{0};
  bool running_ = false;
  std::int64_t frames_ = 0, led_on_ = 0, led_off_ = 0;
  double period_s_ = 0.01;
  Clock::time_point started_, last_status_;
  mutable std::mutex mutex_;
  std::string start_line_;
};

}  // namespace df3d::capture::emulation
