#include "peer_socket.h"

#include <linux/sockios.h>
#include <netdb.h>
#include <sys/ioctl.h>
#include <sys/socket.h>

#include <cstring>
#include <string>

namespace posetree::daemon {

std::int64_t unacknowledged_bytes(const zmq::message_t& frame) {
  // ZMQ_SRCFD is deprecated because a descriptor can be reused once its connection closes: the
  // worst a stale one gives here is another connection's count, for one request.
  const int fd = zmq_msg_get(const_cast<zmq_msg_t*>(frame.handle()), ZMQ_SRCFD);
  if (fd < 0) return -1;
  int queued = 0;
  if (ioctl(fd, SIOCOUTQ, &queued) != 0) return -1;
  return queued;
}

int sender_descriptor(const zmq::message_t& frame) {
  zmq_msg_t* handle = const_cast<zmq_msg_t*>(frame.handle());
  const int fd = zmq_msg_get(handle, ZMQ_SRCFD);
  const char* address = zmq_msg_gets(handle, "Peer-Address");
  if (fd < 0 || address == nullptr) return -1;
  sockaddr_storage peer{};
  socklen_t size = sizeof peer;
  if (getpeername(fd, reinterpret_cast<sockaddr*>(&peer), &size) != 0) return -1;
  if (peer.ss_family == AF_UNIX) {
    // libzmq ends an ipc peer's address with ":uid:gid:pid" (SO_PEERCRED).
    ucred cred{};
    socklen_t cred_size = sizeof cred;
    if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &cred_size) != 0) return -1;
    const std::string tail = ":" + std::to_string(cred.uid) + ":" + std::to_string(cred.gid) + ":" +
                             std::to_string(cred.pid);
    const std::size_t length = std::strlen(address);
    return length >= tail.size() && tail == address + (length - tail.size()) ? fd : -1;
  }
  char host[NI_MAXHOST];  // libzmq's numeric getnameinfo of a TCP peer
  if (getnameinfo(reinterpret_cast<sockaddr*>(&peer), size, host, sizeof host, nullptr, 0,
                  NI_NUMERICHOST) != 0)
    return -1;
  return std::strcmp(host, address) == 0 ? fd : -1;
}

}  // namespace posetree::daemon
