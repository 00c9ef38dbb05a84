#include "df3d/capture/arduino.h"

#include <fcntl.h>
#include <fmt/core.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <sstream>

#include "df3d/util/error.h"

namespace df3d::capture {
namespace {

using Clock = std::chrono::steady_clock;

speed_t BaudConstant(int baud, const std::string& port) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    default:
      ThrowInputError("{}: baud rate {} is not one of 9600, 19200, 38400, 57600, 115200, 230400", port, baud);
  }
}

bool StartsWith(const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; }

}  // namespace

Arduino::Arduino(ArduinoOptions options) : options_(std::move(options)) {
  const std::string& port = options_.port;
  const speed_t speed = BaudConstant(options_.baud, port);
  fd_ = ::open(port.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) ThrowInputError("{}: cannot open the Arduino's serial port: {}", port, std::strerror(errno));
  termios tio{};
  if (::tcgetattr(fd_, &tio) != 0) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    ThrowInputError("{}: not a serial port: {}", port, std::strerror(error));
  }
  ::cfmakeraw(&tio);
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  ::tcsetattr(fd_, TCSANOW, &tio);
  ::tcflush(fd_, TCIOFLUSH);

  const auto deadline = Clock::now() + std::chrono::duration<double>(options_.connect_timeout_s);
  try {
    while (Clock::now() < deadline) {
      WriteLine("HELLO");
      const std::string line = ReadLine(0.5);
      if (StartsWith(line, "DF3D-TRIGGER")) {
        version_ = line.size() > 13 ? line.substr(13) : "";
        return;
      }
    }
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  ::close(fd_);
  fd_ = -1;
  ThrowInputError(
      "{}: no answer to HELLO from a df3d trigger Arduino in {} s (is tools/arduino/df3d_trigger "
      "uploaded, and the baud rate {}?)",
      port, options_.connect_timeout_s, options_.baud);
}

Arduino::~Arduino() {
  if (fd_ >= 0) ::close(fd_);
}

void Arduino::WriteLine(const std::string& line) {
  const std::string data = line + "\n";
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd_, data.data() + done, data.size() - done);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) {
      pollfd p{fd_, POLLOUT, 0};
      ::poll(&p, 1, 100);
      continue;
    }
    if (n < 0) ThrowInputError("{}: writing to the Arduino failed: {}", options_.port, std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
}

std::string Arduino::ReadLine(double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (true) {
    const std::size_t end = buffer_.find('\n');
    if (end != std::string::npos) {
      std::string line = buffer_.substr(0, end);
      buffer_.erase(0, end + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty()) continue;
      return line;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return "";
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(left));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) continue;
    if (p.revents & (POLLHUP | POLLERR)) {
      ThrowInputError("{}: the Arduino's serial port closed (unplugged?)", options_.port);
    }
    char chunk[256];
    const ssize_t n = ::read(fd_, chunk, sizeof chunk);
    if (n > 0) buffer_.append(chunk, static_cast<std::size_t>(n));
    if (n < 0 && errno != EAGAIN && errno != EINTR) {
      ThrowInputError("{}: reading from the Arduino failed: {}", options_.port, std::strerror(errno));
    }
    if (buffer_.size() > 4096) buffer_.clear();  // garbage without line ends
  }
}

void Arduino::Start(double fps, std::int64_t frames, std::int64_t led_on, std::int64_t led_off) {
  if (frames < 1 || frames > 2147483647 || !(fps >= 2.0 && fps <= 10000.0)) {
    ThrowInputError("{}: {} frames at {} fps: the trigger sketch takes 1 to 2^31-1 frames at 2 to 10000 fps",
                    options_.port, frames, fps);
  }
  WriteLine(fmt::format("START {} {} {} {}", fps, frames, led_on, led_off));
  const auto deadline = Clock::now() + std::chrono::duration<double>(options_.silence_timeout_s);
  while (Clock::now() < deadline) {
    const std::string line = ReadLine(options_.silence_timeout_s);
    if (StartsWith(line, "OK")) return;
    if (StartsWith(line, "ERR")) ThrowInputError("{}: the Arduino refused START: {}", options_.port, line);
  }
  ThrowInputError("{}: the Arduino did not acknowledge START in {} s", options_.port,
                  options_.silence_timeout_s);
}

ArduinoEvent Arduino::Next() {
  while (true) {
    const std::string line = ReadLine(options_.silence_timeout_s);
    if (line.empty()) {
      ThrowInputError("{}: the Arduino stopped answering (no status line for {} s)", options_.port,
                      options_.silence_timeout_s);
    }
    std::istringstream words(line);
    std::string kind;
    words >> kind;
    ArduinoEvent event;
    if (kind == "STATUS") {
      int led = 0;
      words >> event.pulses >> led;
      event.led = led != 0;
      return event;
    }
    if (kind == "DONE") {
      event.kind = ArduinoEvent::Kind::kDone;
      words >> event.pulses;
      return event;
    }
    if (kind == "ERR") ThrowInputError("{}: the Arduino reports an error: {}", options_.port, line);
    // Anything else (a late OK, a HELLO answer) is not an event.
  }
}

std::int64_t Arduino::Stop() {
  try {
    WriteLine("STOP");
    const auto deadline = Clock::now() + std::chrono::duration<double>(1.0);
    while (Clock::now() < deadline) {
      const std::string line = ReadLine(1.0);
      if (StartsWith(line, "STOPPED")) {
        std::istringstream words(line.substr(7));
        std::int64_t pulses = -1;
        words >> pulses;
        return pulses;
      }
    }
  } catch (const InputError&) {
  }
  return -1;
}

}  // namespace df3d::capture
