"""Test helper (not installed): publish numbered messages for the bag recorder test.

At start it publishes one latched ffsr_msgs/ObstacleArray on ``/test/latched``
(transient_local, KeepLast(1)) and prints ``READY``. Once a subscriber (the recorder)
has joined each topic of ``--await`` (default: the three volatile ones), it publishes
``--count`` std_msgs/Int32 on ``/test/numbers`` (data 0, 1, ...) and as many
ffsr_msgs/BaseDisturbance on ``/test/disturbance`` (plan_id ``p<i>``, elapsed ``i``),
calls its own introspected service ``/test/set_obstacles`` ``--calls`` times, waits
until every reliable reader acknowledged every message and prints
``PUBLISHED <count>``. Exits on SIGINT or after ``--lifetime`` seconds.
"""

import argparse
import sys
import time

import rclpy
from geometry_msgs.msg import Point32, Polygon
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.service_introspection import ServiceIntrospectionState
from std_msgs.msg import Int32

from ffsr_msgs.msg import BaseDisturbance, Obstacle, ObstacleArray
from ffsr_msgs.srv import SetObstacles

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
VOLATILE_TOPICS = ['/test/numbers', '/test/disturbance', '/test/set_obstacles/_service_event']


def triangle(obstacle_id: str) -> Obstacle:
    return Obstacle(id=obstacle_id, polygon=Polygon(points=[
        Point32(x=0.0, y=0.0), Point32(x=1.0, y=0.0), Point32(x=0.0, y=1.0)]))


class Publisher(Node):
    def __init__(self):
        super().__init__('ffsr_test_bag_publisher')
        self.latched = self.create_publisher(ObstacleArray, '/test/latched', LATCHED)
        self.numbers = self.create_publisher(Int32, '/test/numbers', RELIABLE)
        self.disturbance = self.create_publisher(BaseDisturbance, '/test/disturbance', RELIABLE)
        self.service = self.create_service(SetObstacles, '/test/set_obstacles', self.on_set)
        self.service.configure_introspection(self.get_clock(), RELIABLE,
                                             ServiceIntrospectionState.CONTENTS)
        self.client = self.create_client(SetObstacles, '/test/set_obstacles')
        msg = ObstacleArray(obstacles=[triangle('first'), triangle('second')])
        msg.header.frame_id = 'world'
        self.latched.publish(msg)

    def on_set(self, request, response):
        response.success = True
        response.message = ','.join(o.id for o in request.obstacles.obstacles)
        return response


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('--count', type=int, default=100)
    ap.add_argument('--calls', type=int, default=2)
    ap.add_argument('--lifetime', type=float, default=120.0)
    ap.add_argument('--await', dest='topics', nargs='+', default=VOLATILE_TOPICS)
    args = ap.parse_args()
    rclpy.init()
    node = Publisher()
    print('READY', flush=True)
    deadline = time.monotonic() + args.lifetime
    published = False
    try:
        while rclpy.ok() and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
            if published or min(node.count_subscribers(t) for t in args.topics) == 0:
                continue
            for i in range(args.count):
                node.numbers.publish(Int32(data=i))
                node.disturbance.publish(BaseDisturbance(plan_id=f'p{i}', elapsed=float(i),
                                                         complete=i == args.count - 1))
            for i in range(args.calls):
                request = SetObstacles.Request()
                request.obstacles.obstacles = [triangle(f'call{i}')]
                rclpy.spin_until_future_complete(node, node.client.call_async(request),
                                                 timeout_sec=10.0)
            for pub in (node.numbers, node.disturbance):
                pub.wait_for_all_acked(Duration(seconds=10))
            print(f'PUBLISHED {args.count}', flush=True)
            published = True
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
