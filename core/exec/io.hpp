#pragma once
// The transports core/ is handed. Implementations live in drivers/linux (files, sockets, serial
// ports) and drivers/sim (memory); firmware/ chooses. Protocol code sees only bytes.
#include <cstddef>
#include <cstdint>
#include <span>

namespace gatsbi::exec {

// Outcome of an I/O call: bytes moved, or a reason. Never throws.
enum class IoStatus : std::uint8_t {
  kOk = 0,
  kWouldBlock,   // nothing available now (non-blocking)
  kClosed,       // the peer or device went away; the owner may reopen
  kError,        // any other failure; see the implementation's counters
};

struct IoResult {
  IoStatus status = IoStatus::kOk;
  std::size_t bytes = 0;
};

// A byte stream: serial port, pty, TCP, or memory pipe. Non-blocking; partial reads and writes.
class ByteStream {
 public:
  virtual ~ByteStream() = default;
  virtual IoResult read(std::span<std::uint8_t> out) = 0;
  virtual IoResult write(std::span<const std::uint8_t> in) = 0;
};

// A datagram endpoint (UDP or memory). receive() returns one datagram per call.
class Datagram {
 public:
  virtual ~Datagram() = default;
  virtual IoResult receive(std::span<std::uint8_t> out) = 0;
  virtual IoResult send(std::span<const std::uint8_t> in) = 0;
};

// Append-only storage for the flight log and the mission checkpoint.
class Storage {
 public:
  virtual ~Storage() = default;
  // Appends bytes at the end; all-or-error (a partial append is reported as kError).
  virtual IoResult append(std::span<const std::uint8_t> bytes) = 0;
  // Makes everything appended so far durable (fsync on a file).
  virtual IoStatus flush() = 0;
};

}  // namespace gatsbi::exec
