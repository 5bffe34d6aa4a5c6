<!-- error: not_a_robot.urdf:2: document: root element is <sdf>, expected <robot> -->
<sdf version="1.6"><model name="m"/></sdf>
