# The CAN frames a node sends in one bus cycle, carried as one Zenoh sample on
# <ns>/can/<channel> beside single CanFrame samples: the zenoh python-can
# interface's batch, which spares the receivers a sample (and its wake-up) per
# frame. Each frame keeps its own stamp; receivers see them one by one, in order.
CanFrame[] frames
