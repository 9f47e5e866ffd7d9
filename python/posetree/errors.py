"""What a failed call raises: the daemon's status and message, or a timeout."""

# The protocol's StatusCode values by name (as `posetree` prints them).
STATUS_NAMES = {0: "Ok", 1: "Malformed", 2: "Oversized", 3: "UnknownRequest", 4: "OutOfRange",
                5: "InvalidArgument", 6: "Unavailable", 7: "Internal", 8: "Busy"}


class PosetreeError(Exception):
    """The daemon refused a request: `status` (StatusCode value), `status_name`, `message`."""

    def __init__(self, status, message):
        self.status = status
        self.status_name = STATUS_NAMES.get(status, "Status%d" % status)
        self.message = message
        super().__init__("%s: %s" % (self.status_name, message))


class PosetreeTimeout(PosetreeError, TimeoutError):
    """No reply within the client's timeout (status None): the request may still have run."""

    def __init__(self, message):
        PosetreeError.__init__(self, -1, message)
        self.status = None
        self.status_name = "Timeout"
