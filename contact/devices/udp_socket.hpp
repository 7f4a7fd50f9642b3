// A small IPv4 UDP socket for the device drivers and their simulated peers: resolve, bind,
// connect, send, and receive with a timeout (poll), reporting the true size of a datagram that
// is longer than the buffer. Errors come back as text naming the address; nothing throws.
#pragma once

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace sram {

/// host:port as text.
inline std::string endpoint_text(const sockaddr_in& a) {
  char buf[INET_ADDRSTRLEN] = {0};
  inet_ntop(AF_INET, &a.sin_addr, buf, sizeof buf);
  return std::string(buf) + ":" + std::to_string(ntohs(a.sin_port));
}

/// Resolves an IPv4 address or host name (getaddrinfo); false with `error` when it does not.
inline bool resolve_ipv4(const std::string& host, int port, sockaddr_in& out, std::string& error) {
  if (port < 0 || port > 65535) {
    error = "port " + std::to_string(port) + " is not in 0..65535";
    return false;
  }
  // Dotted digits that are not an IPv4 address are refused here, not sent to a name server.
  if (!host.empty() && host.find_first_not_of("0123456789.") == std::string::npos) {
    in_addr ip{};
    if (inet_pton(AF_INET, host.c_str(), &ip) != 1) {
      error = "address '" + host + "' is not a valid IPv4 address";
      return false;
    }
    out = sockaddr_in{};
    out.sin_family = AF_INET;
    out.sin_addr = ip;
    out.sin_port = htons(static_cast<uint16_t>(port));
    return true;
  }
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  int rc = getaddrinfo(host.c_str(), nullptr, &hints, &res);
  if (rc != 0 || !res) {
    error = "address '" + host + "' does not resolve (" + gai_strerror(rc) + ")";
    return false;
  }
  out = *reinterpret_cast<sockaddr_in*>(res->ai_addr);
  out.sin_port = htons(static_cast<uint16_t>(port));
  freeaddrinfo(res);
  return true;
}

class UdpSocket {
 public:
  UdpSocket() = default;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;
  ~UdpSocket() { close(); }

  /// Binds to host:port (port 0: the OS chooses). False with `error` ("port in use", ...).
  bool bind(const std::string& host, int port, std::string& error) {
    sockaddr_in a{};
    if (!resolve_ipv4(host, port, a, error)) return false;
    close();
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) {
      error = std::string("socket: ") + std::strerror(errno);
      return false;
    }
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      error = "cannot bind " + endpoint_text(a) + ": " + std::strerror(errno);
      close();
      return false;
    }
    return true;
  }
  /// Only datagrams from `peer` are received afterwards; send() goes there.
  bool connect(const sockaddr_in& peer, std::string& error) {
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&peer), sizeof peer) != 0) {
      error = "cannot connect to " + endpoint_text(peer) + ": " + std::strerror(errno);
      return false;
    }
    return true;
  }
  int local_port() const {
    sockaddr_in a{};
    socklen_t n = sizeof a;
    if (fd_ < 0 || getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n) != 0) return 0;
    return ntohs(a.sin_port);
  }
  bool send(const void* data, size_t size) { return ::send(fd_, data, size, MSG_NOSIGNAL) == static_cast<ssize_t>(size); }
  bool send_to(const void* data, size_t size, const sockaddr_in& to) {
    return ::sendto(fd_, data, size, MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&to), sizeof to) ==
           static_cast<ssize_t>(size);
  }
  /// Waits up to timeout_ms for one datagram. Returns its full size (which may exceed `capacity`:
  /// the rest is cut off), 0 on timeout, -1 on an error (errno kept, e.g. ECONNREFUSED after an
  /// ICMP port-unreachable on a connected socket).
  long receive(void* buf, size_t capacity, int timeout_ms, sockaddr_in* from = nullptr) {
    pollfd p{fd_, POLLIN, 0};
    int rc = ::poll(&p, 1, timeout_ms);
    if (rc <= 0) return rc == 0 ? 0 : -1;
    sockaddr_in a{};
    socklen_t n = sizeof a;
    ssize_t got = ::recvfrom(fd_, buf, capacity, MSG_TRUNC, reinterpret_cast<sockaddr*>(&a), &n);
    if (got < 0) return -1;
    if (from) *from = a;
    // An empty datagram is still a datagram: report it as size 0 would read as a timeout.
    return got == 0 ? -2 : static_cast<long>(got);
  }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  bool is_open() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

/// receive() returns this for an empty (0-byte) datagram.
constexpr long kEmptyDatagram = -2;

}  // namespace sram
