// The wire (SPEC §1, and the checked forms of WIRE-CHECKED): the command decoder and the telemetry encoder.
//
// Commands: 0xAA action int32-LE (6 bytes, no CRC), or 0xAC action int32-LE CRC-8 (7 bytes). The
// decoder scans for either header; a candidate whose CRC fails or whose action is not 0..9 is
// dropped and counted, and the scan resumes at the byte after its header, so a stray header byte
// in garbage never swallows the real packet behind it. Bytes of an incomplete packet wait.
// The checked-form latch (as rdbot.protocol.Decoder(..., latch=True)): once one valid 0xAC has
// been read, a valid 0xAA is refused until restart (counted `seed_refused`, dropped like a
// rejected candidate), so line noise cannot forge a command; before it, both forms are read.
#pragma once
#include <stdint.h>

namespace wire {

constexpr uint8_t COMMAND_HEADER = 0xAA;
constexpr uint8_t CHECKED_COMMAND_HEADER = 0xAC;
constexpr uint8_t TELEMETRY_HEADER = 0xBB;
constexpr uint8_t CHECKED_TELEMETRY_HEADER = 0xBC;
constexpr uint8_t COMMAND_SIZE = 6;
constexpr uint8_t CHECKED_COMMAND_SIZE = 7;
constexpr uint8_t TELEMETRY_SIZE = 12;
constexpr uint8_t MAX_ACTION = 9;
constexpr uint8_t BATTERY_UNKNOWN = 255;

enum Action : uint8_t {
  HEARTBEAT = 0, FWD = 1, BACK = 2, LEFT = 3, RIGHT = 4, STOP = 5,
  UNLOCK = 6, OPEN_SERVO = 7, CLOSE_SERVO = 8, LCD_MSG = 9,
};

enum Event : uint8_t { EVENT_NONE = 0, EVENT_OBSTACLE = 1, EVENT_HATCH_OPENED = 2 };

struct Command {
  uint8_t action;
  int32_t arg;
  bool checked;  // it came in the 0xAC form
};

struct DecoderStats {
  uint32_t bytes_in;
  uint32_t packets;
  uint32_t dropped_bytes;  // bytes that belonged to no packet (pending bytes are not counted yet)
  uint32_t crc_failures;
  uint32_t unknown_actions;
  uint32_t seed_refused;  // valid 0xAA packets refused after the latch closed
};

class CommandDecoder {
 public:
  CommandDecoder();
  // Take one byte; then call `next` until it returns false to collect the packets it completed.
  void push(uint8_t byte);
  bool next(Command& out);
  const DecoderStats& stats() const { return stats_; }

 private:
  void drop(uint8_t count);
  uint8_t buf_[CHECKED_COMMAND_SIZE];
  uint8_t length_;
  bool latched_;  // a valid 0xAC has been read: 0xAA is refused until restart
  DecoderStats stats_;
};

struct TelemetryFields {
  uint8_t left, right, front, back;  // cm
  int16_t imu_deg;
  uint8_t button, event;
  uint8_t distance;  // int8 delta (0xBB) or the uint8 odometer (0xBC), as a byte
  uint8_t battery;
};

// The 12 bytes of a telemetry packet, CRC-8 last; `checked` picks 0xBC over 0xBB.
void encode_telemetry(const TelemetryFields& t, bool checked, uint8_t out[TELEMETRY_SIZE]);

}  // namespace wire
