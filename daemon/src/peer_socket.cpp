#include "peer_socket.h"

#include <linux/sockios.h>
#include <sys/ioctl.h>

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

}  // namespace posetree::daemon
