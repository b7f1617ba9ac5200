from glob import glob

from setuptools import find_packages, setup

package_name = 'aba_acquisition'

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
            'accelerometer_node = aba_acquisition.accelerometer_node:main',
            'gps_node = aba_acquisition.gps_node:main',
            'tacho_node = aba_acquisition.tacho_node:main',
            'aba-record = aba_acquisition.record_node:main',
            'aba-play = aba_acquisition.cli_play:main',
        ],
    },
)
