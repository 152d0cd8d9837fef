// The only file of the project that includes the Linux CAN headers.
#include "drivers/can/socketcan_bus.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/netlink.h>
#include <linux/can/raw.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace robotenis::can {

namespace {

// Error and malformed frames skipped by one receive() before it gives up the
// call, so that a flood of error reports cannot hold the control loop.
constexpr int kMaxSkippedPerReceive = 64;
// Bytes of an error frame (linux/can/error.h): controller status, error counters.
constexpr std::size_t kErrCtrlByte = 1;
constexpr std::size_t kErrTxCounterByte = 6;
constexpr std::size_t kErrRxCounterByte = 7;

// Characters of a (possibly over-long) interface name quoted in a message.
constexpr int kMaxQuotedNameChars = 32;
constexpr std::int64_t kNsPerSecond = 1000000000;
constexpr std::int64_t kNsPerUs = 1000;
constexpr std::int64_t kUsPerMs = 1000;
// poll() takes an int of milliseconds; longer waits are cut to this (11.5 days).
constexpr std::int64_t kMaxPollMs = 1000000000;

void copy_name(char* dst, std::size_t size, const char* src) {
  std::size_t i = 0;
  for (; src != nullptr && src[i] != '\0' && i + 1 < size; ++i) {
    dst[i] = src[i];
  }
  dst[i] = '\0';
}

// "CAN interface 'can0': <what> (<the system's reason>)": the one line a user reads.
Error open_error(const char* iface, Status code, const char* what, int os_errno) {
  if (os_errno != 0) {
    return make_error(code, "CAN interface '%.*s': %s (%s)", kMaxQuotedNameChars, iface, what, std::strerror(os_errno));
  }
  return make_error(code, "CAN interface '%.*s': %s", kMaxQuotedNameChars, iface, what);
}

// The name and the filters, checked; the filters in the kernel's form.
Result<void> check_request(const char* iface, const SocketCanBus::Options& options, can_filter* kfilters) {
  if (iface == nullptr || iface[0] == '\0') {
    return open_error("", Status::kInvalidArgument, "empty interface name", 0);
  }
  if (std::strlen(iface) > SocketCanBus::kMaxNameLength) {
    return open_error(iface, Status::kInvalidArgument, "interface name longer than 15 characters", 0);
  }
  if (options.n_filters > SocketCanBus::kMaxFilters) {
    return open_error(iface, Status::kInvalidArgument, "more than 32 receive filters", 0);
  }
  if (options.n_filters > 0 && options.filters == nullptr) {
    return open_error(iface, Status::kInvalidArgument, "receive filter count without filters", 0);
  }
  for (std::size_t i = 0; i < options.n_filters; ++i) {
    const Filter& f = options.filters[i];
    const std::uint32_t limit = f.extended ? CAN_EFF_MASK : CAN_SFF_MASK;
    if (f.id > limit || f.mask > limit) {
      return open_error(iface, Status::kInvalidArgument, "receive filter id or mask beyond the identifier width", 0);
    }
    // The format bit is always compared: a standard filter never passes an
    // extended frame with the same low bits. Remote frames pass like data frames.
    kfilters[i].can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0U);
    kfilters[i].can_mask = f.mask | CAN_EFF_FLAG;
  }
  return {};
}

// Closes the socket unless released: every failure after socket() closes it.
class SocketGuard {
 public:
  explicit SocketGuard(int fd) : fd_(fd) {}
  ~SocketGuard() {
    if (fd_ >= 0) {
      close(fd_);
    }
  }
  SocketGuard(const SocketGuard&) = delete;
  SocketGuard& operator=(const SocketGuard&) = delete;
  int get() const { return fd_; }
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }

 private:
  int fd_;
};

Result<int> open_raw_socket(const char* iface) {
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    // No CAN support in the kernel (can.ko / can-raw.ko not loaded).
    const Status code = (e == EAFNOSUPPORT || e == EPROTONOSUPPORT) ? Status::kUnavailable : Status::kIoError;
    return open_error(iface, code, "cannot open a raw CAN socket", e);
  }
  return fd;
}

// The interface is a CAN interface, and up.
Result<void> check_interface(int fd, const char* iface) {
  ifreq ifr{};
  copy_name(ifr.ifr_name, IFNAMSIZ, iface);
  if (ioctl(fd, SIOCGIFHWADDR, &ifr) != 0) {
    return open_error(iface, Status::kIoError, "cannot read the interface type", errno);
  }
  if (ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    return open_error(iface, Status::kUnavailable, "not a CAN interface", 0);
  }
  if (ioctl(fd, SIOCGIFFLAGS, &ifr) != 0) {
    return open_error(iface, Status::kIoError, "cannot read the interface flags", errno);
  }
  if ((ifr.ifr_flags & IFF_UP) == 0) {
    return open_error(iface, Status::kUnavailable, "interface is down", 0);
  }
  return {};
}

// Receive filters, error frames, CAN FD frames (to count them), kernel time
// stamps, drop counting and the receive buffer.
Result<void> set_socket_options(int fd, const char* iface, const SocketCanBus::Options& options,
                                const can_filter* kfilters) {
  if (options.n_filters > 0) {
    const auto len = static_cast<socklen_t>(options.n_filters * sizeof(can_filter));
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, kfilters, len) != 0) {
      return open_error(iface, Status::kIoError, "cannot set the receive filters", errno);
    }
  }
  const can_err_mask_t err_mask = CAN_ERR_MASK;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0) {
    return open_error(iface, Status::kIoError, "cannot enable error frames", errno);
  }
  // CAN FD frames are read so that they can be counted as malformed on this
  // classic-CAN bus instead of vanishing unseen. Older kernels lack the option.
  const int on = 1;
  (void)setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on);
  if (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0) {
    return open_error(iface, Status::kIoError, "cannot enable kernel time stamps", errno);
  }
  // Drop counting; frames are still received where the kernel lacks it.
  (void)setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);
  if (options.receive_buffer_bytes > 0 &&
      setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &options.receive_buffer_bytes, sizeof options.receive_buffer_bytes) != 0) {
    return open_error(iface, Status::kIoError, "cannot set the receive buffer size", errno);
  }
  return {};
}

Result<void> bind_to(int fd, const char* iface, unsigned int index) {
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    return open_error(iface, e == ENODEV || e == ENETDOWN ? Status::kUnavailable : Status::kIoError,
                      "cannot bind the CAN socket", e);
  }
  return {};
}

std::int64_t to_ns(const timespec& t) {
  return static_cast<std::int64_t>(t.tv_sec) * kNsPerSecond + static_cast<std::int64_t>(t.tv_nsec);
}

std::uint64_t monotonic_now_us() {
  timespec mono{};
  clock_gettime(CLOCK_MONOTONIC, &mono);
  return static_cast<std::uint64_t>(to_ns(mono) / kNsPerUs);
}

// The kernel stamps frames on CLOCK_REALTIME; the control loop runs on
// CLOCK_MONOTONIC. The frame's age is the same on both clocks.
std::uint64_t realtime_stamp_to_monotonic_us(const timespec& stamp) {
  timespec real{};
  timespec mono{};
  clock_gettime(CLOCK_REALTIME, &real);
  clock_gettime(CLOCK_MONOTONIC, &mono);
  std::int64_t age_ns = to_ns(real) - to_ns(stamp);
  if (age_ns < 0) {
    age_ns = 0;
  }
  const std::int64_t t_ns = to_ns(mono) - age_ns;
  return t_ns > 0 ? static_cast<std::uint64_t>(t_ns / kNsPerUs) : 0;
}

// Appends one rtnetlink attribute; returns the attribute (to nest in) or null if it does not fit.
rtattr* add_attr(nlmsghdr* h, std::size_t cap, unsigned short type, const void* data, std::size_t len) {
  const std::size_t at = NLMSG_ALIGN(h->nlmsg_len);
  if (at + RTA_SPACE(len) > cap) {
    return nullptr;
  }
  auto* a = reinterpret_cast<rtattr*>(reinterpret_cast<unsigned char*>(h) + at);
  a->rta_type = type;
  a->rta_len = static_cast<unsigned short>(RTA_LENGTH(len));
  if (len > 0) {
    std::memcpy(reinterpret_cast<unsigned char*>(a) + RTA_LENGTH(0), data, len);
  }
  h->nlmsg_len = static_cast<std::uint32_t>(at + RTA_SPACE(len));
  return a;
}

void end_nest(nlmsghdr* h, rtattr* a) {
  a->rta_len = static_cast<unsigned short>(reinterpret_cast<unsigned char*>(h) + h->nlmsg_len -
                                           reinterpret_cast<unsigned char*>(a));
}

// Room for the restart request (header, ifinfomsg, four attributes) and for the kernel's answer.
constexpr std::size_t kNetlinkRequestBytes = 256;
constexpr std::size_t kNetlinkReplyBytes = 512;
constexpr char kCanKind[] = "can";

// `ip link set IFACE type can restart`: RTM_NEWLINK, IFLA_LINKINFO { IFLA_INFO_KIND "can",
// IFLA_INFO_DATA { IFLA_CAN_RESTART 1 } }. 0, or the errno the kernel answered.
int request_can_restart(unsigned int ifindex) {
  alignas(nlmsghdr) unsigned char buf[kNetlinkRequestBytes]{};
  auto* h = reinterpret_cast<nlmsghdr*>(buf);
  h->nlmsg_len = NLMSG_LENGTH(sizeof(ifinfomsg));
  h->nlmsg_type = RTM_NEWLINK;
  h->nlmsg_flags = NLM_F_REQUEST | NLM_F_ACK;
  auto* ifi = reinterpret_cast<ifinfomsg*>(buf + NLMSG_HDRLEN);
  ifi->ifi_family = AF_UNSPEC;
  ifi->ifi_index = static_cast<int>(ifindex);
  const std::uint32_t one = 1;
  rtattr* info = add_attr(h, sizeof buf, IFLA_LINKINFO, nullptr, 0);
  (void)add_attr(h, sizeof buf, IFLA_INFO_KIND, kCanKind, sizeof kCanKind);
  rtattr* data = add_attr(h, sizeof buf, IFLA_INFO_DATA, nullptr, 0);
  (void)add_attr(h, sizeof buf, IFLA_CAN_RESTART, &one, sizeof one);
  end_nest(h, data);
  end_nest(h, info);
  const int fd = socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
  if (fd < 0) {
    return errno;
  }
  sockaddr_nl kernel{};
  kernel.nl_family = AF_NETLINK;
  int result = 0;
  if (sendto(fd, buf, h->nlmsg_len, 0, reinterpret_cast<const sockaddr*>(&kernel), sizeof kernel) < 0) {
    result = errno;
  } else {
    alignas(nlmsghdr) unsigned char reply[kNetlinkReplyBytes]{};
    const ssize_t n = recv(fd, reply, sizeof reply, 0);
    const auto* r = reinterpret_cast<const nlmsghdr*>(reply);
    if (n < 0) {
      result = errno;
    } else if (static_cast<std::size_t>(n) >= NLMSG_HDRLEN + sizeof(nlmsgerr) && r->nlmsg_type == NLMSG_ERROR) {
      nlmsgerr err{};
      std::memcpy(&err, reply + NLMSG_HDRLEN, sizeof err);
      result = -err.error;  // 0: acknowledged
    }
  }
  close(fd);
  return result;
}

}  // namespace

void SocketCanBus::restart_if_due() {
  if (restart_us_ == 0 || state_ != ErrorState::kBusOff) {
    return;
  }
  const std::uint64_t now = monotonic_now_us();
  if (now < next_restart_at_us_) {
    return;
  }
  next_restart_at_us_ = now + restart_us_;
  ++stats_.restart_requests;
  const int e = request_can_restart(ifindex_);
  if (e != 0) {
    ++stats_.restart_failures;
    stats_.last_restart_errno = e;
  }
}

SocketCanBus::SocketCanBus(int fd, const char* iface) : fd_(fd) { copy_name(iface_, sizeof iface_, iface); }

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) {
    close(fd_);
  }
}

Result<std::unique_ptr<SocketCanBus>> SocketCanBus::open(const char* iface, const Filter* filters,
                                                         std::size_t n_filters) {
  Options o;
  o.filters = filters;
  o.n_filters = n_filters;
  return open(iface, o);
}

Result<std::unique_ptr<SocketCanBus>> SocketCanBus::open(const char* iface, const Options& options) {
  can_filter kfilters[kMaxFilters]{};
  ROBOTENIS_TRY(check_request(iface, options, kfilters));
  const unsigned int index = if_nametoindex(iface);
  if (index == 0) {
    return open_error(iface, Status::kUnavailable, "not found", errno);
  }
  int raw_fd = -1;
  ROBOTENIS_ASSIGN_OR_RETURN(raw_fd, open_raw_socket(iface));
  SocketGuard fd(raw_fd);
  ROBOTENIS_TRY(check_interface(fd.get(), iface));
  ROBOTENIS_TRY(set_socket_options(fd.get(), iface, options, kfilters));
  ROBOTENIS_TRY(bind_to(fd.get(), iface, index));
  std::unique_ptr<SocketCanBus> bus(new SocketCanBus(fd.release(), iface));
  bus->ifindex_ = index;
  bus->restart_us_ = options.bus_off_restart_us;
  return bus;
}

Status SocketCanBus::wait_readable(std::int64_t timeout_us) {
  pollfd p{};
  p.fd = fd_;
  p.events = POLLIN;
  const std::int64_t ms = timeout_us <= 0 ? 0 : (timeout_us + kUsPerMs - 1) / kUsPerMs;
  const int n = poll(&p, 1, static_cast<int>(ms > kMaxPollMs ? kMaxPollMs : ms));
  if (n > 0) {
    return Status::kOk;
  }
  if (n == 0 || errno == EINTR) {
    return Status::kTimeout;
  }
  return Status::kIoError;
}

Status SocketCanBus::DoSend(const Frame& frame) {
  const std::uint32_t limit = frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK;
  if (frame.dlc > CAN_MAX_DLEN || frame.id > limit) {
    ++counters_.malformed;
    return Status::kInvalidArgument;
  }
  if (state_ == ErrorState::kBusOff) {
    return Status::kBusOff;
  }
  can_frame cf{};
  cf.can_id = frame.id | (frame.extended ? CAN_EFF_FLAG : 0U) | (frame.remote ? CAN_RTR_FLAG : 0U);
  cf.len = frame.dlc;
  if (!frame.remote) {
    std::memcpy(cf.data, frame.data.data(), frame.dlc);
  }
  const ssize_t n = write(fd_, &cf, sizeof cf);
  if (n == static_cast<ssize_t>(sizeof cf)) {
    ++counters_.frames_sent;
    counters_.bits_sent += frame_bits_on_wire(frame);
    return Status::kOk;
  }
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
    ++counters_.tx_queue_full;
    return Status::kWouldBlock;
  }
  return Status::kIoError;
}

namespace {

// The kernel's time stamp of a received frame, if it sent one; the running
// total of frames the socket dropped goes to `rx_dropped`.
bool read_control_messages(msghdr& msg, timespec& stamp, std::uint64_t& rx_dropped) {
  bool stamped = false;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) {
      continue;
    }
    if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof stamp)) {
      std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
      stamped = true;
    } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
      std::uint32_t drops = 0;
      std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
      rx_dropped = drops;  // the kernel reports the socket's running total
    }
  }
  return stamped;
}

// A classic data or remote frame in the project's form (no time stamp yet).
Frame from_kernel(const canfd_frame& cf) {
  Frame out;
  out.extended = (cf.can_id & CAN_EFF_FLAG) != 0;
  out.remote = (cf.can_id & CAN_RTR_FLAG) != 0;
  out.id = cf.can_id & (out.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  out.dlc = cf.len;
  if (!out.remote) {
    std::memcpy(out.data.data(), cf.data, cf.len);
  }
  return out;
}

}  // namespace

Status SocketCanBus::DoReceive(Frame& out) {
  restart_if_due();
  for (int skipped = 0; skipped < kMaxSkippedPerReceive; ++skipped) {
    canfd_frame cf{};
    iovec iov{};
    iov.iov_base = &cf;
    iov.iov_len = sizeof cf;
    alignas(cmsghdr) unsigned char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;

    const ssize_t n = recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        return Status::kWouldBlock;
      }
      if (errno == EINTR) {
        continue;
      }
      return Status::kIoError;
    }
    timespec stamp{};
    const bool stamped = read_control_messages(msg, stamp, counters_.rx_dropped);
    if ((msg.msg_flags & MSG_TRUNC) != 0 || n != static_cast<ssize_t>(CAN_MTU)) {
      // A CAN FD frame (CANFD_MTU), or anything else that is not a classic frame.
      ++counters_.malformed;
      continue;
    }
    if ((cf.can_id & CAN_ERR_FLAG) != 0) {
      on_error_frame(cf.can_id, cf.data);
      continue;
    }
    if (cf.len > CAN_MAX_DLEN) {
      ++counters_.malformed;
      continue;
    }
    out = from_kernel(cf);
    if (stamped) {
      out.timestamp_us = realtime_stamp_to_monotonic_us(stamp);
    } else {
      ++stats_.timestamps_missing;
      out.timestamp_us = monotonic_now_us();
    }
    ++counters_.frames_received;
    return Status::kOk;
  }
  return Status::kWouldBlock;
}

void SocketCanBus::on_error_frame(std::uint32_t can_id, const std::uint8_t* data) {
  ++counters_.error_frames;
  const std::uint32_t cls = can_id & CAN_ERR_MASK;
  stats_.last_error_class = cls;
#ifdef CAN_ERR_CNT
  if ((cls & CAN_ERR_CNT) != 0) {
    stats_.tx_error_counter = data[kErrTxCounterByte];
    stats_.rx_error_counter = data[kErrRxCounterByte];
  }
#endif
  if ((cls & CAN_ERR_BUSOFF) != 0) {
    if (state_ != ErrorState::kBusOff) {
      ++stats_.bus_offs;
      next_restart_at_us_ = monotonic_now_us() + restart_us_;
    }
    state_ = ErrorState::kBusOff;
    return;
  }
  if ((cls & CAN_ERR_RESTARTED) != 0) {
    ++stats_.restarts;
    state_ = ErrorState::kErrorActive;
  }
  if ((cls & CAN_ERR_CRTL) != 0) {
    const std::uint8_t crtl = data[kErrCtrlByte];
    if ((crtl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      state_ = ErrorState::kErrorPassive;
    } else if ((crtl & CAN_ERR_CRTL_ACTIVE) != 0) {
      state_ = ErrorState::kErrorActive;
    }
  }
}

}  // namespace robotenis::can
