#!/usr/bin/python3
# Keeps the web view open in headless Chromium, as a user watching, until the server has been
# gone for 3 s (or MAX_SECONDS pass); then prints how many overlay and view pictures the page
# loaded and closes the browser. Used by scripts/measure-web-view.sh.
# Usage: open-web-view.py URL MAX_SECONDS
import sys
import time

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service

options = Options()
options.binary_location = "/usr/bin/chromium"
for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000"]:
    options.add_argument(a)
driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
try:
    driver.get(sys.argv[1])
    end = time.time() + float(sys.argv[2])
    gone_since = None
    while time.time() < end:
        time.sleep(0.5)
        if driver.execute_script("return window.easyreg && window.easyreg.connection") == "unreachable":
            gone_since = gone_since or time.time()
            if time.time() - gone_since > 3:
                break
        else:
            gone_since = None
    print("overlay loads", driver.execute_script("return window.easyreg.overlayLoads"),
          "views loads", driver.execute_script("return window.easyreg.viewsLoads"))
finally:
    driver.quit()
