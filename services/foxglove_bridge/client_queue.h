// The bounded queue of frames waiting to be sent to one WebSocket client
// (docs/foxglove.md, "A slow client"): a full queue drops its oldest frame
// to take the new one, and counts it, so that a client that reads slowly
// gets the newest data late rather than holding anything up. Not
// thread-safe: the server guards it. C++17 (see protocol.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <utility>

namespace iac::foxglove {

// A frame and how it goes on the wire.
struct Frame {
  std::string data;
  bool text = false;  // JSON (a status); else binary (Message Data)
};

class ClientQueue {
 public:
  // Holds at most `capacity` frames (at least 1).
  explicit ClientQueue(std::size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}

  // Appends `f`; when full, drops the oldest frame first and returns true.
  bool Push(Frame f) {
    bool dropped = false;
    if (frames_.size() >= capacity_) {
      frames_.pop_front();
      ++dropped_;
      dropped = true;
    }
    frames_.push_back(std::move(f));
    return dropped;
  }
  // Takes the oldest frame out; the queue must not be empty.
  Frame Pop() {
    Frame f = std::move(frames_.front());
    frames_.pop_front();
    return f;
  }
  bool empty() const { return frames_.empty(); }
  std::size_t size() const { return frames_.size(); }
  std::size_t capacity() const { return capacity_; }
  // Frames dropped since the queue was made.
  std::uint64_t dropped() const { return dropped_; }

 private:
  std::size_t capacity_;
  std::deque<Frame> frames_;
  std::uint64_t dropped_ = 0;
};

}  // namespace iac::foxglove
