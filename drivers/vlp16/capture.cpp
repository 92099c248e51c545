#include "drivers/vlp16/capture.hpp"

#include <cstdio>

#include "drivers/vlp16/decoder.hpp"

namespace gatsbi::vlp16 {

CaptureError CaptureReader::open(std::span<const std::uint8_t> file) {
  file_ = file;
  raw_index_ = 0;
  pcap_error_ = PcapError::kNone;
  if (file.empty()) return state_ = CaptureError::kEmpty;
  if (looksLikePcap(file)) {
    format_ = CaptureFormat::kPcap;
    pcap_error_ = pcap_.open(file);
    return state_ = (pcap_error_ == PcapError::kNone) ? CaptureError::kNone : CaptureError::kPcap;
  }
  format_ = CaptureFormat::kRawPayloads;
  if (file.size() % kDataPacketBytes != 0) return state_ = CaptureError::kNotACapture;
  return state_ = CaptureError::kNone;
}

CaptureError CaptureReader::next(CapturePayload& out) {
  if (state_ != CaptureError::kNone) return state_;
  if (format_ == CaptureFormat::kPcap) {
    UdpDatagram datagram;
    pcap_error_ = pcap_.next(datagram);
    if (pcap_error_ == PcapError::kEndOfCapture) {
      pcap_error_ = PcapError::kNone;
      return state_ = CaptureError::kEndOfCapture;
    }
    if (pcap_error_ != PcapError::kNone) return state_ = CaptureError::kPcap;
    out.bytes = datagram.payload;
    out.src_port = datagram.src_port;
    out.dst_port = datagram.dst_port;
    out.capture_time_ns = datagram.capture_time_ns;
    out.index = datagram.record_index;
    return CaptureError::kNone;
  }
  const std::size_t at = raw_index_ * kDataPacketBytes;
  if (at >= file_.size()) return state_ = CaptureError::kEndOfCapture;
  out.bytes = file_.subspan(at, kDataPacketBytes);
  out.src_port = kDefaultDataPort;
  out.dst_port = kDefaultDataPort;
  out.capture_time_ns = 0;
  out.index = raw_index_++;
  return CaptureError::kNone;
}

void CaptureReader::describeError(char* buffer, std::size_t capacity) const {
  if (capacity == 0) return;
  buffer[0] = '\0';
  switch (state_) {
    case CaptureError::kNone:
    case CaptureError::kEndOfCapture: return;
    case CaptureError::kNotOpen: std::snprintf(buffer, capacity, "capture not opened"); return;
    case CaptureError::kEmpty: std::snprintf(buffer, capacity, "empty file"); return;
    case CaptureError::kNotACapture:
      std::snprintf(buffer, capacity, "not a pcap file, and its size %zu is not a multiple of %zu (raw VLP-16 payloads)",
                    file_.size(), kDataPacketBytes);
      return;
    case CaptureError::kPcap:
      std::snprintf(buffer, capacity, "%s at byte %zu (record %llu)", toString(pcap_error_), pcap_.offset(),
                    static_cast<unsigned long long>(pcap_.counters().records));
      return;
  }
}

}  // namespace gatsbi::vlp16
