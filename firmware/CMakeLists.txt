# The deployable controller (links, control law, supervisor, threads, main) composes planner and
# rt. It holds no code yet: the robot/sensor links and the firmware come with later issues.
add_library(firmware INTERFACE)
target_link_libraries(firmware INTERFACE planner rt)
