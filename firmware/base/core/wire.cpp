// The command decoder's scan and the telemetry encoder.
#include "wire.h"

#include "crc8.h"

namespace wire {

CommandDecoder::CommandDecoder() : buf_{}, length_(0), latched_(false), stats_{} {}

void CommandDecoder::push(uint8_t byte) {
  ++stats_.bytes_in;
  buf_[length_++] = byte;  // `next` always leaves room: it runs after every push
}

void CommandDecoder::drop(uint8_t count) {
  for (uint8_t i = count; i < length_; ++i) buf_[i - count] = buf_[i];
  length_ -= count;
}

bool CommandDecoder::next(Command& out) {
  while (length_) {
    const uint8_t header = buf_[0];
    if (header != COMMAND_HEADER && header != CHECKED_COMMAND_HEADER) {
      ++stats_.dropped_bytes;
      drop(1);
      continue;
    }
    const bool checked = header == CHECKED_COMMAND_HEADER;
    const uint8_t size = checked ? CHECKED_COMMAND_SIZE : COMMAND_SIZE;
    if (length_ < size) return false;
    if (checked && crc8(buf_, COMMAND_SIZE) != buf_[COMMAND_SIZE]) {
      ++stats_.crc_failures;
    } else if (buf_[1] > MAX_ACTION) {
      ++stats_.unknown_actions;
    } else if (!checked && latched_) {
      ++stats_.seed_refused;
    } else {
      out.action = buf_[1];
      out.arg = int32_t(uint32_t(buf_[2]) | uint32_t(buf_[3]) << 8 | uint32_t(buf_[4]) << 16 |
                        uint32_t(buf_[5]) << 24);
      out.checked = checked;
      latched_ = latched_ || checked;
      ++stats_.packets;
      drop(size);
      return true;
    }
    ++stats_.dropped_bytes;  // a rejected candidate: its header goes, the scan resumes behind it
    drop(1);
  }
  return false;
}

void encode_telemetry(const TelemetryFields& t, bool checked, uint8_t out[TELEMETRY_SIZE]) {
  out[0] = checked ? CHECKED_TELEMETRY_HEADER : TELEMETRY_HEADER;
  out[1] = t.left;
  out[2] = t.right;
  out[3] = t.front;
  out[4] = t.back;
  out[5] = uint8_t(uint16_t(t.imu_deg) & 0xFF);
  out[6] = uint8_t(uint16_t(t.imu_deg) >> 8);
  out[7] = t.button;
  out[8] = t.event;
  out[9] = t.distance;
  out[10] = t.battery;
  out[11] = crc8(out, TELEMETRY_SIZE - 1);
}

}  // namespace wire
