#include "df3d/capture/arduino.h"

#include <gtest/gtest.h>

#include <chrono>

#include "arduino_emulator.h"
#include "df3d/util/error.h"

namespace df3d::capture {
namespace {

using emulation::ArduinoEmulator;
using emulation::EmulatorOptions;

ArduinoOptions Options(const std::string& port) {
  ArduinoOptions options;
  options.port = port;
  options.connect_timeout_s = 1.0;
  options.silence_timeout_s = 1.5;
  return options;
}

TEST(Arduino, HandshakesPulsesAndReportsTheEnd) {
  ArduinoEmulator emulator;
  ASSERT_FALSE(emulator.port().empty());
  Arduino arduino(Options(emulator.port()));
  EXPECT_EQ(arduino.version(), "1");
  arduino.Start(100.0, 150, 50, 100);
  EXPECT_EQ(emulator.start_line(), "START 100 150 50 100");
  ArduinoEvent event = arduino.Next();
  while (event.kind != ArduinoEvent::Kind::kDone) {
    EXPECT_GT(event.pulses, 0);
    event = arduino.Next();
  }
  EXPECT_EQ(event.pulses, 150);
}

TEST(Arduino, StopsOnRequestAndSaysHowManyPulsesWentOut) {
  ArduinoEmulator emulator;
  Arduino arduino(Options(emulator.port()));
  arduino.Start(100.0, 100000, 0, 0);
  const std::int64_t pulses = arduino.Stop();
  EXPECT_GE(pulses, 1);
  EXPECT_LT(pulses, 100000);
}

TEST(Arduino, OneThatStopsAnsweringIsAnErrorNamingThePort) {
  EmulatorOptions options;
  options.silent_after = 20;
  ArduinoEmulator emulator(options);
  Arduino arduino(Options(emulator.port()));
  arduino.Start(100.0, 1000, 0, 0);  // 10 s of pulses; it falls silent after 0.2 s
  const auto start = std::chrono::steady_clock::now();
  bool done = false;
  std::string error;
  try {
    while (!done) done = arduino.Next().kind == ArduinoEvent::Kind::kDone;
  } catch (const InputError& e) {
    error = e.what();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_FALSE(done);
  EXPECT_NE(error.find(emulator.port() + ": the Arduino stopped answering"), std::string::npos) << error;
  EXPECT_LT(seconds, 3.0);  // found by the silence timeout (1.5 s), not by the end of the pulses
}

TEST(Arduino, ABoardWithoutTheSketchIsNotMistakenForOne) {
  EmulatorOptions options;
  options.answer_hello = false;
  ArduinoEmulator emulator(options);
  try {
    Arduino arduino(Options(emulator.port()));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no answer to HELLO"), std::string::npos) << e.what();
  }
}

TEST(Arduino, AMissingPortIsAnErrorNamingIt) {
  try {
    Arduino arduino(Options("/dev/ttyNOSUCHPORT"));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/ttyNOSUCHPORT: cannot open"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace df3d::capture
