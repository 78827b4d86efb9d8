# uav-crowd on the official ROS 2 Jazzy image: colcon build, then `ros2 run`.
# Not built on the project's own machines (they have no Docker engine); kept buildable by hand.
FROM ros:jazzy

RUN apt-get update && apt-get install -y --no-install-recommends \
        python3-pip python3-numpy python3-yaml python3-matplotlib python3-tqdm \
    && rm -rf /var/lib/apt/lists/*
# torch (CPU) and the MCAP writers are not in Ubuntu's archive for Jazzy.
RUN pip3 install --break-system-packages --no-cache-dir \
        --index-url https://download.pytorch.org/whl/cpu torch==2.13.0 \
    && pip3 install --break-system-packages --no-cache-dir \
        mcap==1.6.0 mcap-ros2-support==0.6.0 gymnasium==1.4.0 pettingzoo==1.27.0

WORKDIR /ws
COPY src/ src/
RUN . /opt/ros/jazzy/setup.sh && colcon build --event-handlers console_cohesion-

ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["ros2", "run", "sim_world", "world_node"]
