# One NTP-style exchange between a host and the time reference (the low-level host). The host sends
# `client_sent` (its clock, ns since the UNIX epoch); the reference answers with it and its own clock
# when the request arrived and when the answer left. With the host's clock at the answer's arrival
# these are the four timestamps of an offset and a round trip.
int64 client_sent
int64 server_received
int64 server_sent
