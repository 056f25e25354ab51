"""The suite's Fast DDS profile: which environment gets it, and what the file says."""

import xml.etree.ElementTree as ET

from rrr_redundancy.config import config_file
from rrr_redundancy.nodes.dds_profile import PROFILE_VARIABLES, use_suite_profile

NS = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def test_an_environment_without_a_profile_gets_the_suites():
    env = {}
    path = use_suite_profile(env)
    assert path == str(config_file('fastdds_profile.xml'))
    assert env == {'FASTRTPS_DEFAULT_PROFILES_FILE': path}
    env = {'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp'}
    assert use_suite_profile(env) == path and env['FASTRTPS_DEFAULT_PROFILES_FILE'] == path


def test_a_profile_of_the_users_or_another_rmw_is_left_alone():
    for name in PROFILE_VARIABLES:
        env = {name: '/home/bed/my_profile.xml'}
        assert use_suite_profile(env) is None
        assert env == {name: '/home/bed/my_profile.xml'}
    env = {'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'}
    assert use_suite_profile(env) is None
    assert env == {'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'}


def test_the_profile_is_the_default_participant_with_a_three_second_lease():
    root = ET.parse(config_file('fastdds_profile.xml')).getroot()
    participants = root.findall('f:profiles/f:participant', NS)
    assert [p.get('is_default_profile') for p in participants] == ['true']
    disc = participants[0].find('f:rtps/f:builtin/f:discovery_config', NS)
    assert disc.find('f:leaseDuration/f:sec', NS).text == '3'
    assert disc.find('f:leaseAnnouncement/f:sec', NS).text == '1'
