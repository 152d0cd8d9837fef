#include "drivers/can/memory_bus.hpp"

namespace robotenis::can {

namespace {

constexpr std::size_t kMaxDlc = kMaxDataBytes;  // classic CAN

bool valid_for_sending(const Frame& f) {
  if (f.dlc > kMaxDlc) {
    return false;
  }
  return f.extended ? f.id <= kMaxExtendedId : f.id <= kMaxStandardId;
}

bool rule_matches(const FaultRule& r, const Frame& f) {
  if (r.format == FrameFormat::kStandard && f.extended) {
    return false;
  }
  if (r.format == FrameFormat::kExtended && !f.extended) {
    return false;
  }
  return (f.id & r.mask) == (r.id & r.mask);
}

}  // namespace

MemoryBus::MemoryBus(std::size_t rx_capacity, std::size_t max_in_flight, std::size_t max_rules)
    : rx_capacity_(rx_capacity), in_flight_(max_in_flight > 0 ? max_in_flight : rx_capacity), rules_(max_rules) {
  spare_.state_ = ErrorState::kBusOff;
}

MemoryBus::Endpoint& MemoryBus::attach() { return attach(rx_capacity_); }

MemoryBus::Endpoint& MemoryBus::attach(std::size_t rx_capacity) {
  if (endpoint_count_ == endpoints_.size()) {
    ++attach_refused_;
    return spare_;
  }
  Endpoint& e = endpoints_[endpoint_count_++];
  e.bus_ = this;
  e.rx_.reset(rx_capacity);
  return e;
}

void MemoryBus::recover_bus_off() {
  if (bus_off_recovery_us_ == 0) {
    return;
  }
  for (std::size_t i = 0; i < endpoint_count_; ++i) {
    Endpoint& e = endpoints_[i];
    if (e.state_ == ErrorState::kBusOff && now_us_ - e.bus_off_since_us_ >= bus_off_recovery_us_) {
      e.state_ = ErrorState::kErrorActive;
      ++e.counters_.error_frames;
      ++bus_off_recoveries_;
    }
  }
}

void MemoryBus::set_time_us(std::uint64_t t_us) {
  if (t_us > now_us_) {
    now_us_ = t_us;
  }
  recover_bus_off();
  // Deliver due frames earliest first; equal times keep the sending order,
  // which is the queue order.
  for (;;) {
    std::size_t best = in_flight_.size();
    for (std::size_t i = 0; i < in_flight_.size(); ++i) {
      const InFlight& f = in_flight_.at(i);
      if (f.due_us <= now_us_ && (best == in_flight_.size() || f.due_us < in_flight_.at(best).due_us)) {
        best = i;
      }
    }
    if (best == in_flight_.size()) {
      return;
    }
    const InFlight due = in_flight_.at(best);
    in_flight_.erase(best);
    deliver(due.from, due.frame, due.due_us);
  }
}

Status MemoryBus::add_fault(const FaultRule& rule) {
  if (rule.first == 0 || rule.bad_dlc > kMaxDlcCode) {
    return Status::kInvalidArgument;
  }
  if (!rules_.push(RuleSlot{rule, 0})) {
    return Status::kCapacityExceeded;
  }
  return Status::kOk;
}

void MemoryBus::clear_faults() { rules_.clear(); }

void MemoryBus::force_bus_off(bool on) {
  for (std::size_t i = 0; i < endpoint_count_; ++i) {
    force_bus_off(endpoints_[i], on);
  }
}

void MemoryBus::force_bus_off(Endpoint& endpoint, bool on) {
  force_error_state(endpoint, on ? ErrorState::kBusOff : ErrorState::kErrorActive);
}

void MemoryBus::force_error_state(Endpoint& endpoint, ErrorState state) {
  if (endpoint.bus_ != this) {
    return;  // the spare endpoint, or another bus's
  }
  if (endpoint.state_ != state) {
    endpoint.state_ = state;
    ++endpoint.counters_.error_frames;
    if (state == ErrorState::kBusOff) {
      endpoint.bus_off_since_us_ = now_us_;
    }
  }
}

Status MemoryBus::transmit(const Endpoint& from, const Frame& frame) {
  Frame f = frame;
  bool drop = false;
  std::uint64_t delay_us = 0;
  bool corrupted = false;
  for (std::size_t i = 0; i < rules_.size(); ++i) {
    RuleSlot& slot = rules_.at(i);
    const FaultRule& r = slot.rule;
    if (!rule_matches(r, frame)) {
      continue;
    }
    ++slot.matched;
    if (slot.matched < r.first || (r.count != 0 && slot.matched >= std::uint64_t{r.first} + r.count)) {
      continue;
    }
    switch (r.action) {
      case FaultAction::kDrop: drop = true; break;
      case FaultAction::kDelay: delay_us = delay_us > r.delay_us ? delay_us : r.delay_us; break;
      case FaultAction::kCorruptData:
        for (std::size_t b = 0; b < f.data.size(); ++b) {
          f.data[b] = static_cast<std::uint8_t>(f.data[b] ^ r.data_xor[b]);
        }
        corrupted = true;
        break;
      case FaultAction::kCorruptDlc:
        f.dlc = r.bad_dlc;
        for (std::size_t b = f.dlc; b < f.data.size(); ++b) {
          f.data[b] = 0;
        }
        corrupted = true;
        break;
    }
  }
  if (drop) {
    ++faults_.dropped;
    return Status::kOk;
  }
  if (corrupted) {
    ++faults_.corrupted;
  }
  if (delay_us > 0) {
    if (!in_flight_.push(InFlight{f, &from, now_us_ + delay_us})) {
      ++faults_.in_flight_full;
      return Status::kWouldBlock;
    }
    ++faults_.delayed;
    return Status::kOk;
  }
  deliver(&from, f, now_us_);
  return Status::kOk;
}

void MemoryBus::deliver(const Endpoint* from, const Frame& frame, std::uint64_t stamp_us) {
  Frame f = frame;
  f.timestamp_us = stamp_us;
  for (std::size_t i = 0; i < endpoint_count_; ++i) {
    Endpoint& e = endpoints_[i];
    if (&e == from || e.state_ == ErrorState::kBusOff) {
      continue;
    }
    if (f.dlc > kMaxDlc) {
      ++e.counters_.malformed;
      continue;
    }
    if (!e.rx_.push(f)) {
      ++e.counters_.rx_dropped;
    }
  }
}

Status MemoryBusEndpoint::DoSend(const Frame& frame) {
  if (!valid_for_sending(frame)) {
    ++counters_.malformed;
    return Status::kInvalidArgument;
  }
  if (state_ == ErrorState::kBusOff || bus_ == nullptr) {
    return Status::kBusOff;
  }
  const Status s = bus_->transmit(*this, frame);
  if (s == Status::kWouldBlock) {
    ++counters_.tx_queue_full;
    return s;
  }
  const std::uint32_t bits = frame_bits_on_wire(frame);
  ++counters_.frames_sent;
  counters_.bits_sent += bits;
  bus_->bits_on_bus_ += bits;
  return s;
}

Status MemoryBusEndpoint::DoReceive(Frame& out) {
  if (!rx_.pop(out)) {
    return Status::kWouldBlock;
  }
  ++counters_.frames_received;
  return Status::kOk;
}

}  // namespace robotenis::can
