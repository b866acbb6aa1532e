# rosdep keys for the Python libraries that ros/rosdistro has no key for (checked against
# rosdistro's rosdep/python.yaml). Add this file to rosdep's sources once, then
# `rosdep install --from-paths src --ignore-src -y` installs them with pip:
#   echo "yaml file://$PWD/src/diff_drive_tracking/config/rosdep.yaml" | \
#       sudo tee /etc/ros/rosdep/sources.list.d/50-diff-drive-tracking.list
#   rosdep update
# The versions the package is tested with are pinned in requirements.txt.
python3-mcap-pip:
  '*':
    pip:
      packages: [mcap]
python3-optuna-pip:
  '*':
    pip:
      packages: [optuna]
python3-osqp-pip:
  '*':
    pip:
      packages: [osqp]
