# Summary of the comparison between the measured streams and the twin.

# stamp: time of the latest data included.
std_msgs/Header header

ComparisonRow[] rows
