from glob import glob

from setuptools import find_packages, setup

package_name = 'crossing_detector'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['data/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ABA crossing maintainers',
    maintainer_email='maintainers@aba-crossing.org',
    description=open('package.xml').read().split('<description>')[1].split('</description>')[0],
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'localizer_node = crossing_detector.localizer_node:main',
            'detector_node = crossing_detector.detector_node:main',
            'crossing-diagnose = crossing_detector.cli_diagnose:main',
            'crossing-calibrate = crossing_detector.cli_calibrate:main',
            'crossing-report = crossing_detector.cli_report:main',
            'crossing-batch = crossing_detector.cli_batch:main',
            'crossing-score = crossing_detector.cli_score:main',
            'crossing-fleet = crossing_detector.cli_fleet:main',
        ],
    },
)
