from glob import glob

from setuptools import find_packages, setup

package_name = 'aba_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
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
            'aba-bringup = aba_bringup.cli_bringup:main',
            'aba-service = aba_bringup.cli_service:main',
        ],
    },
)
