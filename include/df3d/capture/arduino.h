// The host side of the trigger Arduino (tools/arduino/): a line protocol over USB serial,
// spoken through plain termios.
//
//   host                              Arduino
//   HELLO                         ->  DF3D-TRIGGER <version>
//   START <fps> <frames> <on> <off>  ->  OK <frames>          pulses at fps; LED on in [on, off)
//                                 <-  STATUS <pulses> <led>  once a second
//                                 <-  DONE <pulses>          after the last pulse
//   STOP                          ->  STOPPED <pulses>       (at any time)
//   anything wrong                ->  ERR <reason>
#pragma once

#include <cstdint>
#include <string>

namespace df3d::capture {

struct ArduinoOptions {
  std::string port = "/dev/ttyACM0";
  int baud = 115200;
  // An Arduino resets when the port opens and boots in about 2 s: how long HELLO is retried.
  double connect_timeout_s = 5.0;
  // Longest silence while pulsing (STATUS comes every second) before the Arduino counts as lost.
  double silence_timeout_s = 2.5;
};

// A line from the Arduino while it pulses.
struct ArduinoEvent {
  enum class Kind { kStatus, kDone } kind = Kind::kStatus;
  std::int64_t pulses = 0;
  bool led = false;
};

class Arduino {
 public:
  // Opens the port and shakes hands. Throws InputError naming the port if it cannot be opened,
  // or if no DF3D-TRIGGER answer comes in connect_timeout_s.
  explicit Arduino(ArduinoOptions options);
  ~Arduino();
  Arduino(const Arduino&) = delete;
  Arduino& operator=(const Arduino&) = delete;

  // Starts `frames` trigger pulses at `fps`, the LED on from pulse `led_on` until `led_off`
  // (led_on == led_off: never). Throws InputError unless the Arduino acknowledges.
  void Start(double fps, std::int64_t frames, std::int64_t led_on, std::int64_t led_off);
  // The next STATUS or DONE line; throws InputError after silence_timeout_s without one, or on ERR.
  ArduinoEvent Next();
  // Stops pulsing and switches the LED off; returns the pulses sent (-1 if no answer came).
  std::int64_t Stop();

  const std::string& version() const { return version_; }

 private:
  // The next line within `timeout_s`, without the line end; empty on timeout.
  std::string ReadLine(double timeout_s);
  void WriteLine(const std::string& line);

  ArduinoOptions options_;
  int fd_ = -1;
  std::string buffer_;
  std::string version_;
};

}  // namespace df3d::capture
